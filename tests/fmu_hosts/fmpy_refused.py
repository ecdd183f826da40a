"""FMPy with a Python logger sets a parameter the FMU refuses, then exits (the issue's Python 3.13 case).

usage: fmpy_refused.py FMU NAME VALUE   (prints one JSON line: the exception and the logged messages)
"""

import json
import sys

import fmpy

path, name, value = sys.argv[1:4]
messages = []


def logger(env, instance, status, category, message):
    messages.append([int(status), message.decode("utf-8", "replace")])


try:
    fmpy.simulate_fmu(path, stop_time=0.01, start_values={name: value}, debug_logging=True, logger=logger)
    raised = None
except Exception as exc:  # FMPy raises on a status >= error
    raised = f"{type(exc).__name__}: {exc}"
print(json.dumps({"raised": raised, "messages": messages}))
