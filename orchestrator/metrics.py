"""``orchestrator.metrics``, as the manual named it before the subpackages (issue 35): the metrics are now
:mod:`orchestrator.report.metrics`, and this name stays for the scripts written against the old one
(``from orchestrator.metrics import after_event``)."""

from orchestrator.report.metrics import *  # noqa: F401, F403
from orchestrator.report.metrics import after_event  # noqa: F401
