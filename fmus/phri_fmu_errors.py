"""The failure a phri-cosim slave raises once it has logged why (:class:`FmuCallFailed`)."""


class FmuCallFailed(Exception):
    """An FMI call failed and the slave has logged why: the bridge returns fmi2Error without a second message."""
