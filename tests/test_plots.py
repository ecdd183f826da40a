"""The figures of rotorsim.plot: structure of the returned Figure, not pixels.

References: the data each figure is drawn from (the forced response of Eqs. 36-40, the
stability map, the order track of rotorsim.orders, the shape functions of App. B at the
nodes), compared with what the figure's axes, lines and labels hold.
"""

import subprocess
import sys

import numpy as np
import pytest
from matplotlib.figure import Figure

from rotorsim import plot
from rotorsim.analysis.critical import critical_speeds
from rotorsim.analysis.forced import response_sweep
from rotorsim.analysis.modal import campbell, whirl
from rotorsim.analysis.stability import stability_map
from rotorsim.orders import track_orders
from rotorsim.profiles import SpeedTable
from rotorsim.simulate import Loads, simulate

from .conftest import RPM


def lines_with_label(ax, text):
    return [ln for ln in ax.get_lines() if text in (ln.get_label() or "")]


def test_the_library_leaves_the_backend_and_pyplot_alone():
    code = (
        "import matplotlib; before = matplotlib.get_backend()\n"
        "import sys, numpy as np\n"
        "from rotorsim import plot\n"
        "fig = plot.stability({'speed_rad_s': np.linspace(0, 10, 5), 'min_log_decrement': np.ones(5),"
        " 'growth_rate_per_s': -np.ones(5), 'regions_rad_s': []})\n"
        "assert matplotlib.get_backend() == before, (before, matplotlib.get_backend())\n"
        "assert 'matplotlib.pyplot' not in sys.modules\n"
        "print('ok')\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env={"MPLBACKEND": "svg", "PATH": ""})
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr


@pytest.fixture(scope="module")
def general_response(general_system):
    speeds = np.linspace(0, 10000, 401) / RPM
    resp = response_sweep(general_system, speeds, gravity=(-9.80665, 0.0))
    regions = stability_map(general_system, speeds)["regions_rad_s"]
    return resp, regions


def test_response_is_a_bode_plot_with_masked_unstable_bands(general_system, general_response):
    resp, regions = general_response
    assert len(regions) >= 1  # the asymmetric shaft's divergence bands
    fig = plot.response(resp, critical_speeds(general_system), unstable_regions=regions, nodes=[1, 8])
    assert isinstance(fig, Figure)
    amp, phase = fig.axes
    assert amp.get_yscale() == "log" and "amplitude" in amp.get_ylabel() and "phase" in phase.get_ylabel()
    assert phase.get_xlabel() == "spin speed (rpm)"
    # a sensible amplitude axis: at most about four decades below the largest value shown
    lo, hi = amp.get_ylim()
    assert lo > 1e-12 and hi / lo < 1e5
    # steady curves are masked inside every unstable band, and the legend says so
    two = lines_with_label(amp, "node 8, 2×")[0]
    x, y = np.asarray(two.get_xdata()), np.asarray(two.get_ydata())
    for a, b in regions:
        inside = (x >= a * RPM) & (x <= b * RPM)
        assert inside.any() and np.all(np.isnan(y[inside]))
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any("unstable" in t and "masked" in t for t in labels)
    # 2× markers sit on the 2× peaks of the steady response, the largest one included
    markers = [ln for ln in amp.get_lines() if ln.get_marker() == "v" and len(ln.get_xdata())]
    g = resp.gravity_2x[:, resp.nodes.index(8)].copy()
    for a, b in regions:
        g[(resp.speed >= a) & (resp.speed <= b)] = np.nan
    top = resp.speed[np.nanargmax(g)] * RPM
    assert any(np.any(np.isclose(m.get_xdata(), top)) for m in markers)
    # critical-speed lines labelled with their values
    texts = [t.get_text().strip() for t in amp.texts]
    assert any(t.startswith("2556") for t in texts)


def test_runup_has_tracked_orders_and_labelled_critical_speeds(general_system):
    res = simulate(
        general_system,
        SpeedTable.ramp(2000 / RPM, 3200 / RPM, 3000 / RPM),
        0.4,
        sample_rate=2000,
        modes=6,
        loads=Loads(gravity=(-9.80665, 0.0)),
        initial="sag",
    )
    crit = critical_speeds(general_system)
    fig = plot.runup(res, critical_speeds=crit, nodes=[1, 8], title="ramp")
    amp, phase = fig.axes
    one = lines_with_label(amp, "node 8, 1×")[0]
    two = lines_with_label(amp, "node 8, 2×")[0]
    track = track_orders(res)
    np.testing.assert_allclose(one.get_ydata(), track.amplitude(1)[:, res.node_index(8)], equal_nan=True)
    np.testing.assert_allclose(two.get_ydata(), track.amplitude(2)[:, res.node_index(8)], equal_nan=True)
    assert phase.get_xlabel() == "spin speed (rpm)"
    assert "Hann window of 4 revolutions" in phase.get_title()
    assert any(t.get_text().strip() == "2556/2558" for t in amp.texts)  # the degenerate pair, one label
    assert "raw radius (incl. sag)" in [t.get_text() for t in fig.legends[0].get_texts()]
    assert plot.runup(res, speed_unit="rad/s").axes[1].get_xlabel() == "spin speed (rad/s)"


def test_mode_shapes_are_normalised_interpolated_and_show_the_supports(general_system):
    modes = whirl(general_system, 20000 / RPM)
    fig = plot.mode_shapes(general_system, modes, count=3)
    assert len(fig.axes) == 3
    nodes_x = general_system.node_x
    for ax in fig.axes:
        assert "deflection" in ax.get_ylabel()
        shape = [ln for ln in ax.get_lines() if ln.get_label() in ("Y", "Z") or ln.get_linestyle() in ("-", "--")]
        curves = [ln for ln in shape if len(ln.get_xdata()) > 2 * len(nodes_x)]  # interpolated, not node to node
        assert curves
        peak = max(np.nanmax(np.abs(ln.get_ydata())) for ln in curves if ln.get_linestyle() == "-")
        assert peak == pytest.approx(1.0, abs=1e-12)
        bearings = [ln for ln in ax.get_lines() if ln.get_marker() == "^"]
        np.testing.assert_allclose(
            np.sort(bearings[0].get_xdata()),
            np.sort([nodes_x[general_system.station_fe_node[b.node - 1]] for b in general_system.bearings]),
        )
    assert fig.get_suptitle().startswith("Mode shapes")
    assert "disk" in [t.get_text() for t in fig.legends[0].get_texts()]


def test_orbit_is_smooth_and_states_its_window(general_system):
    res = simulate(general_system, SpeedTable.constant(8000 / RPM), 0.2, sample_rate=1000, modes=6, loads=Loads(), initial="sag")
    fig = plot.orbit(res, node=4, revolutions=5)
    ax = fig.axes[0]
    smooth = lines_with_label(ax, "interpolated")[0]
    samples = lines_with_label(ax, "samples")[0]
    # 7.5 samples per revolution in; 72 per revolution drawn over the 4.9 revolutions they span
    assert len(samples.get_xdata()) < 40 and len(smooth.get_xdata()) >= 72 * 4.8
    title = ax.get_title()
    assert "node 4" in title and "revolutions" in title and " s," in title and "rpm" in title


def test_campbell_and_stability_return_figures(general_system):
    data = campbell(general_system, np.linspace(0, 10000, 11) / RPM, n_modes=4)
    fig = plot.campbell(data, critical_speeds(general_system), speed_unit="rad/s")
    assert isinstance(fig, Figure) and fig.axes[0].get_xlabel() == "spin speed (rad/s)"
    st = stability_map(general_system, np.linspace(0, 10000, 41) / RPM)
    fig = plot.stability(st)
    assert len(fig.axes) == 2 and fig.axes[1].get_xlabel() == "spin speed (rpm)"
    with pytest.raises(ValueError, match="speed_unit"):
        plot.stability(st, speed_unit="Hz")
