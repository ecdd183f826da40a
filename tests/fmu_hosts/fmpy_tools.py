"""FMPy helpers shared by the host scripts (imported inside the subprocess only)."""

from __future__ import annotations

from fmpy import extract, read_model_description
from fmpy.fmi1 import calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

MESSAGES: list[tuple[str, int, str]] = []


def _logger(env, instance, status, category, message):
    MESSAGES.append((instance.decode(), int(status), message.decode(errors="replace")))


CALLBACKS = fmi2CallbackFunctions()
CALLBACKS.logger = fmi2CallbackLoggerTYPE(_logger)
CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(free)


class Slave:
    """An FMU2Slave with names instead of value references, debug logging on."""

    def __init__(self, path, name="rotor", unzipped=None):
        self.md = read_model_description(path)
        self.dir = unzipped or extract(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.fmu = FMU2Slave(
            guid=self.md.guid, unzipDirectory=self.dir, modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name
        )
        self.fmu.instantiate(callbacks=CALLBACKS, loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)
        self.t = 0.0

    def set(self, **values):
        for name, value in values.items():
            name = name.replace("__", ".")
            kind = self.types[name]
            setter = {
                "Real": self.fmu.setReal,
                "Integer": self.fmu.setInteger,
                "Boolean": self.fmu.setBoolean,
                "String": self.fmu.setString,
            }[kind]
            setter([self.vr[name]], [value])

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def init(self, **values):
        self.set(**values)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def step(self, h):
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
