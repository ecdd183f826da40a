#!/usr/bin/env bash
# Regenerate the README's figures from the demo and the commands (run from the repository root).
set -euo pipefail
out="$(mktemp -d)"
rotorsim demo --out "$out/demo" --quiet > /dev/null
cp "$out/demo/runup.png" docs/images/demo-runup.png
cp "$out/demo/campbell.png" docs/images/demo-campbell.png
rotorsim response scenarios/jei_lee_general_rotor.toml --speeds 0:10000:801 --plot docs/images/response-general-rotor.png > /dev/null
rotorsim stability scenarios/jei_lee_general_rotor.toml --speeds 0:30000:601 --plot docs/images/stability-general-rotor.png > /dev/null
rotorsim whirl scenarios/jei_lee_general_rotor.toml --speed 20000 --plot docs/images/modes-general-rotor.png > /dev/null
rotorsim simulate scenarios/instability_band_pass.toml --quiet --plot docs/images/instability-band-pass.png > /dev/null
rotorsim simulate scenarios/gravity_2x_runup.toml --quiet --plot docs/images/gravity-2x-runup.png > /dev/null
rotorsim replay "$out/demo/demo-runup.mcap" --plot "$out/replay.png" > /dev/null
cp "$out/replay-orbit.png" docs/images/demo-orbit.png
rm -rf "$out"
