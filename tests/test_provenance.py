"""What made a result, and what reads it, against the cases a review found: a network another run wrote and someone
edited since, files of the same bytes, the code edited under a running process, figures of a replaced folder,
concurrent copies into the store, previous results a crash must not lose, a signal after the last step."""

from __future__ import annotations

import json
import os
import shutil
import signal
import threading
from pathlib import Path

import pytest

import orchestrator as phri
from orchestrator.errors import InputError
from orchestrator.pipeline import provenance
from orchestrator.storage import manifest, outputs

HERE = Path(__file__).parent
SMALL = HERE / "scenarios" / "small.yaml"
SHORT = {"phases": [{"name": "only"}], "stop": 0.02, "metrics": None, "report": None}


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """The small scenario's results, in a results root of their own."""
    root = tmp_path_factory.mktemp("root")
    return phri.run(phri.load_scenario(SMALL, results=root), root / "small", workers=1)


def test_a_network_another_run_wrote_and_someone_edited_is_refused(small, tmp_path):
    """network_from: SCENARIO/FIT reads that run's fit.npz as its results are read: against their marker."""
    root = tmp_path / "root"
    shutil.copytree(small.out, root / "small")
    uses = tmp_path / "uses.yaml"
    uses.write_text(
        f"extends: {SMALL}\nname: uses\nphases:\n  - {{name: predict, network_from: small/fit}}\n"
        "report: {impedance: null, proposed: predict}\n"
    )
    fine = phri.run(phri.load_scenario(uses, results=root), tmp_path / "fine", workers=1)
    assert fine.complete
    data = bytearray((root / "small" / "fit.npz").read_bytes())
    data[-100] ^= 1  # one bit of a weight, the same size
    (root / "small" / "fit.npz").write_bytes(bytes(data))
    with pytest.raises(InputError, match=r"fit\.npz: changed after the run that wrote it"):
        phri.run(phri.load_scenario(uses, results=root), tmp_path / "edited", workers=1)
    assert not (tmp_path / "edited").exists()


def test_files_of_the_same_bytes_are_each_recorded_by_their_own_path(tmp_path):
    table = "time,x_Hd\n0,0\n0.02,0.001\n"
    (tmp_path / "a.csv").write_text(table)
    (tmp_path / "b.csv").write_text(table)
    scenario = tmp_path / "two.yaml"
    scenario.write_text(
        f"extends: {SMALL}\nname: two\nstop: 0.02\nmetrics: null\nreport: null\nphases:\n"
        "  - name: train\n    runs:\n"
        f"      - {{name: a, parameters: {{human: {{trajectory: table, trajectory_file: {tmp_path / 'a.csv'}}}}}}}\n"
        f"      - {{name: b, parameters: {{human: {{trajectory: table, trajectory_file: {tmp_path / 'b.csv'}}}}}}}\n"
    )
    result = phri.run(phri.load_scenario(scenario), tmp_path / "out", workers=1)
    for run in ("a", "b"):
        meta = json.loads((result.out / f"train-{run}.meta.json").read_text())
        assert meta["parameters"]["human"]["trajectory_file"] == str(tmp_path / f"{run}.csv")


def test_the_code_edited_under_a_running_process_is_refused_in_one_line(monkeypatch):
    provenance.code_identity()
    name = next(iter(provenance._STATS))
    size, mtime = provenance._STATS[name]
    monkeypatch.setitem(provenance._STATS, name, (size, mtime - 1))  # as if the file changed since it was loaded
    with pytest.raises(
        provenance.CodeChanged,
        match=rf"{name}: the code of phri-cosim changed on disk since this "
        r"process loaded it; .* restart its kernel",
    ):
        phri.run(phri.load_scenario(SMALL, overrides=SHORT), workers=1)


def test_a_replaced_folders_figures_are_not_this_results(small, tmp_path):
    first = phri.run(phri.load_scenario(SMALL), tmp_path / "x", workers=1)
    assert first.figures
    phri.run(
        phri.load_scenario(SMALL, overrides={"fmus.human.parameters.stiffness_scale": 2.0}), tmp_path / "x", workers=1
    )
    with pytest.raises(InputError, match="replaced by another run since this result was read"):
        first.figures


def test_two_threads_copying_one_file_into_the_store_both_get_it_whole(tmp_path):
    data = os.urandom(2_000_000)
    name = provenance.store_name("x.bin", provenance.hashlib.sha256(data).hexdigest())
    for round_ in range(20):
        store = tmp_path / f"store{round_}"
        errors, paths = [], []

        def copy() -> None:
            try:
                paths.append(provenance.store_copy(store, name, data))
            except Exception as error:  # noqa: BLE001 - what the test counts
                errors.append(error)

        threads = [threading.Thread(target=copy) for _ in range(2)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        assert errors == [] and all(path.read_bytes() == data for path in paths)
        assert sorted(os.listdir(store)) == [name]  # no temporary copy left


def test_changed_previous_results_are_set_aside_before_the_swap(tmp_path, monkeypatch):
    """A crash at the swap itself must not lose previous results a user edited: they are set aside first."""
    target = tmp_path / "out"
    with outputs.OutputFolder(target) as folder:
        folder.path("run.meta.json").write_text("{}")
        folder.commit()
    with open(target / "run.meta.json", "a") as stream:
        stream.write("my note\n")

    real_rename = os.rename

    def crash(source, destination) -> None:  # the process dies as the new results would go in
        if ".staging-" in str(source) and Path(destination) == outputs.resolved(target):
            raise KeyboardInterrupt
        real_rename(source, destination)

    monkeypatch.setattr(os, "rename", crash)
    with pytest.raises(KeyboardInterrupt), outputs.OutputFolder(target) as folder:
        folder.path("run.meta.json").write_text("{}")
        folder.commit()
    kept = [p for p in tmp_path.iterdir() if p.name.startswith("out.previous-")]
    assert len(kept) == 1 and (kept[0] / "run.meta.json").read_text() == "{}my note\n"
    assert manifest.read(kept[0]) is not None and not (kept[0] / manifest.OWNER_RECORD).exists()


def test_a_signal_after_the_last_step_says_the_results_are_complete(tmp_path):
    def verbose(line: str) -> None:
        if line.startswith("phase predict:"):  # the last batch is over: what is left writes the results
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(phri.Interrupted, match="after the last step; the results are complete") as stopped:
        phri.run(phri.load_scenario(SMALL), tmp_path / "out", workers=1, verbose=verbose)
    assert stopped.value.result.complete
