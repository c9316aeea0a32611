"""A Jupyter kernel that ran scenarios, in its own process and in worker processes, shuts down when asked: exit
code 0, its temporary folders gone (multiprocessing's resource tracker, which ignores SIGTERM, made ipykernel's
shutdown wait for it until jupyter_client ended the kernel by SIGTERM)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).parent.parent
SMALL = REPO / "tests" / "scenarios" / "small.yaml"

jupyter_client = pytest.importorskip("jupyter_client", reason="the test extra installs jupyter_client and ipykernel")


def _execute(client, code: str) -> list[str]:
    """Run ``code`` in the kernel; its errors (ename: evalue)."""
    message = client.execute(code)
    errors = []
    while True:
        reply = client.get_iopub_msg(timeout=600)
        if reply["parent_header"].get("msg_id") != message:
            continue
        if reply["msg_type"] == "error":
            errors.append(f"{reply['content']['ename']}: {reply['content']['evalue']}")
        if reply["msg_type"] == "status" and reply["content"]["execution_state"] == "idle":
            return errors


def _children(pid: int) -> list[str]:
    """The command lines of the processes whose parent is ``pid``."""
    found = []
    for entry in Path("/proc").iterdir():
        try:
            stat = (entry / "stat").read_text()
            if entry.name.isdigit() and int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.append((entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace"))
        except (OSError, ValueError, IndexError):
            continue
    return found


def test_a_kernel_that_ran_scenarios_shuts_down_with_exit_0_and_leaves_nothing(tmp_path):
    from jupyter_client.manager import KernelManager

    manager = KernelManager(kernel_name="python3")
    manager.shutdown_wait_time = 60.0  # SIGTERM only after 30 s: a kernel that waits for a child would get it
    manager.start_kernel(cwd=str(REPO), env={**os.environ, "TMPDIR": str(tmp_path)})
    process = manager.provisioner.process
    client = manager.client()
    client.start_channels()
    try:
        client.wait_for_ready(timeout=120)
        assert (
            _execute(
                client,
                f"""
import orchestrator as phri
small = phri.load_scenario({str(SMALL)!r})
alone = phri.run(small, workers=1)      # every run in the kernel's own process
beside = phri.run(small, workers=2)     # and in worker processes; both results left open
assert alone.complete and beside.complete and alone.metrics == beside.metrics
""",
            )
            == []
        )
        # what ipykernel's shutdown would wait for: a child process left (multiprocessing's resource tracker)
        assert _children(process.pid) == []
    finally:
        client.stop_channels()
        manager.shutdown_kernel(now=False)
    assert process.returncode == 0
    assert [name for name in os.listdir(tmp_path) if name.startswith("phri-")] == []


def test_a_notebook_runs_a_scenario_with_a_progress_widget_then_plots_inline(tmp_path):
    """As Jupyter runs a notebook (nbclient): the run shows a tqdm widget by default (a person is watching), the
    inline backend still draws a figure after it (no global backend change in orchestrator.report.plots), and the kernel
    shuts down with exit code 0."""
    nbformat = pytest.importorskip("nbformat", reason="the test extra installs nbformat and nbclient")
    nbclient = pytest.importorskip("nbclient", reason="the test extra installs nbformat and nbclient")
    notebook = nbformat.v4.new_notebook(
        cells=[
            nbformat.v4.new_code_cell(source)
            for source in (
                f"import orchestrator as phri\nresult = phri.run(phri.load_scenario({str(SMALL)!r}), workers=1)\n"
                "assert result.complete",
                "import matplotlib.pyplot as plt\nplt.plot(result.traces['predict']['human.f_axis'])\nplt.show()",
                "result.close()",
            )
        ]
    )
    kernel = {}

    def started(notebook, **_) -> None:  # nbclient's hook, once the kernel runs: its process, a patient shutdown
        kernel["process"] = client.km.provisioner.process
        client.km.shutdown_wait_time = 60.0

    client = nbclient.NotebookClient(
        notebook,
        timeout=600,
        kernel_name="python3",
        on_notebook_start=started,
        resources={"metadata": {"path": str(REPO)}},
    )
    client.execute(env={**os.environ, "TMPDIR": str(tmp_path)})
    run, plot, _ = (cell.outputs for cell in notebook.cells)
    assert any("application/vnd.jupyter.widget-view+json" in output.get("data", {}) for output in run), run
    assert [output for output in plot if "image/png" in output.get("data", {})], plot
    assert kernel["process"].returncode == 0
    assert [name for name in os.listdir(tmp_path) if name.startswith("phri-")] == []
