"""The executors: local process pool and Ray (embedded, ``num_cpus=2``).

Ray runs real flights (bridge + companion on 127.0.0.1) end to end and must leave the
same run folder and per-flight results as the local executor; a task that fails is a
result; Ctrl-C leaves no bridge or companion behind.
"""

import os
import signal
import subprocess
import sys
import textwrap
import time
from argparse import Namespace
from dataclasses import replace
from pathlib import Path

import pytest

from common.errors import BcpilotError, ConfigError
from training.experiments.evaluate import evaluation_specs, run_many
from training.experiments.executors import (
    CommandJob,
    ExecutorConfig,
    LocalExecutor,
    collect_files,
    executor_from_args,
    make_workspace,
    pack_files,
    rewrite_args,
    unpack_files,
    workspace_path,
)

REPO = Path(__file__).resolve().parents[3]
ray = pytest.importorskip("ray")  # the cluster extra; make test installs it

#: Per-flight fields that must not depend on where a flight ran.
SAME = ("name", "seed", "exit_code", "exit_reason", "completed", "waypoints_passed", "laps",
        "passing_distances_m", "d_bar_m", "sim_s", "alt_min_m", "alt_max_m")  # fmt: skip


def test_workspace_paths_and_argument_rewriting(tmp_path):
    assert workspace_path("runs/x/a.tlog") == "runs/x/a.tlog"
    assert workspace_path("/data/a.tlog") == "_abs/data/a.tlog"
    assert workspace_path("../up/a.tlog").startswith("_abs/")
    cmd = ["py", "-m", "training", "train", "/data/d.npz", "--out", "runs/p.pt", "bc:/m/p.npz"]
    assert rewrite_args(cmd, ["/data/d.npz", "runs/p.pt", "/m/p.npz"]) == [
        "py", "-m", "training", "train", "_abs/data/d.npz", "--out", "runs/p.pt", "bc:_abs/m/p.npz",
    ]  # fmt: skip
    with pytest.raises(BcpilotError, match="cannot ship"):
        pack_files([tmp_path / "missing.npz"])


def test_files_go_out_and_come_back(tmp_path, monkeypatch):
    """Shipped inputs appear in a workspace laid out like the driver's folder (with this
    tree's configs/); what a job wrote under its outputs comes back to the driver's paths."""
    monkeypatch.chdir(tmp_path)
    Path("in").mkdir()
    Path("in/a.txt").write_text("A")
    absolute = tmp_path / "abs.txt"
    absolute.write_text("B")
    root = make_workspace(pack_files(["in/a.txt", str(absolute)]))
    assert (root / "in/a.txt").read_text() == "A"
    assert (root / workspace_path(absolute)).read_text() == "B"
    assert (root / "configs/tracks/task1.yaml").is_file()
    (root / "out/set0/sub").mkdir(parents=True)
    (root / "out/set0/sub/p.pt").write_bytes(b"P")
    (root / "other.txt").write_text("not an output")
    back = collect_files(root, ["out/set0"])
    assert back == {"out/set0/sub/p.pt": b"P"}
    written = unpack_files(back, ["out/set0"])
    assert written == [Path("out/set0/sub/p.pt")] and Path("out/set0/sub/p.pt").read_bytes() == b"P"
    with pytest.raises(BcpilotError, match="under none of"):
        unpack_files({"elsewhere/x": b""}, ["out/set0"])


def test_executor_config_and_flags():
    assert ExecutorConfig().kind == "local"
    with pytest.raises(ValueError, match="ray_address needs kind: ray"):
        ExecutorConfig(ray_address="auto")
    cfg = executor_from_args(Namespace(executor="ray", ray_address="10.0.0.1:6379"))
    assert (cfg.kind, cfg.ray_address) == ("ray", "10.0.0.1:6379")
    with pytest.raises(ConfigError, match="--ray-address needs --executor ray"):
        executor_from_args(Namespace(executor=None, ray_address="auto"))
    base = ExecutorConfig(kind="ray", ray_address="auto")
    assert executor_from_args(Namespace(executor=None, ray_address=None), base) == base


@pytest.fixture
def embedded_ray():
    # per test, not per module: no Ray is left running in this process beside the Ctrl-C
    # test's own driver (its hang was not this, but SIGINT ignored; see that test)
    os.environ.setdefault("RAY_worker_niceness", "0")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def _specs(out_dir, **kw):
    base = dict(pilot="expert", task="task3", runs=2, seed0=31, waypoints=1)
    return evaluation_specs(out_dir=out_dir, **{**base, **kw})


def test_ray_flies_the_same_flights_into_the_same_run_folder(tmp_path, embedded_ray):
    local = run_many(_specs(tmp_path / "local"), workers=2, progress=False)
    far = run_many(_specs(tmp_path / "ray"), workers=2, progress=False,
                   executor=ExecutorConfig(kind="ray"))  # fmt: skip
    assert [r["completed"] for r in local] == [True, True]
    for a, b in zip(local, far, strict=True):
        assert {k: a.get(k) for k in SAME} == {k: b.get(k) for k in SAME}
        assert Path(b["tlog"]).parent == tmp_path / "ray"
    names = {p.name for p in (tmp_path / "local").iterdir()}
    assert names == {p.name for p in (tmp_path / "ray").iterdir()}
    # the columns and samples caches: scoring decoded each tlog once and ran the pipeline
    # once (training.logread, scoring.flight_trajectory), beside the tlog, local and Ray alike
    # and the first flight flew again over MAVLink (ExecutorConfig.mavlink_check), its
    # twin's files brought back from Ray too
    assert names == {f"run{k:02d}{s}" for k in range(2)
                     for s in (".tlog", ".summary.json", ".bridge.log", ".companion.log",
                               ".tlog.columns.npz", ".tlog.samples.npz")} | {
        f"run00-mavlink{s}" for s in (".tlog", ".summary.json", ".bridge.log", ".companion.log")
    }  # fmt: skip
    assert [r["path"] for r in far] == ["inprocess", "inprocess"]
    check = far[0]["mavlink_check"]
    assert check["identical"] and Path(check["tlog"]).parent == tmp_path / "ray"


def test_ray_reports_failed_flights_and_dead_tasks(tmp_path, embedded_ray):
    """A flight that cannot start is a failed flight; a job whose worker dies is retried
    once, then reported with the reason; neither raises."""
    bad = tmp_path / "bad_bridge.yaml"
    bad.write_text("no_such_key: 1\n")
    specs = [replace(s, bridge_config=str(bad)) for s in _specs(tmp_path / "bad", runs=1)]
    (res,) = run_many(specs, progress=False, executor=ExecutorConfig(kind="ray"))
    assert not res["completed"] and res["exit_reason"] == "rollout error"
    assert "no_such_key" in res["failure"]
    # A command that kills the Ray worker running it (its parent), on every try.
    kill = [sys.executable, "-c", "import os, signal; os.kill(os.getppid(), signal.SIGKILL)"]
    ok = [sys.executable, "-c", "import os; os.mkdir('out'); open('out/ok.txt', 'w').write('ok')"]
    jobs = [CommandJob([kill], str(tmp_path / "k.log")),
            CommandJob([ok], "logs/ok.log", outputs=["out"])]  # fmt: skip
    from training.experiments.ray_executor import RayExecutor

    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        results = RayExecutor(ExecutorConfig(kind="ray")).commands(
            jobs, desc="jobs", progress=False, on_result=None
        )
    finally:
        os.chdir(cwd)
    assert results[0].code == -1 and "after 1 retries" in results[0].failed_command
    assert results[1].code == 0 and (tmp_path / "out/ok.txt").read_text() == "ok"
    assert (tmp_path / "logs/ok.log").is_file()


def test_local_executor_runs_command_jobs(tmp_path):
    ok = CommandJob([[sys.executable, "-c", "print('hi')"]], str(tmp_path / "a.log"))
    bad = CommandJob(
        [[sys.executable, "-c", "raise SystemExit(3)"], ["never"]], str(tmp_path / "b.log")
    )
    a, b = LocalExecutor(2).commands([ok, bad], desc="jobs", progress=False, on_result=None)
    assert a.code == 0 and "hi" in (tmp_path / "a.log").read_text()
    assert b.code == 3 and "SystemExit(3)" in b.failed_command


def _flight_processes(seed: int) -> list[str]:
    """Command lines of the bridges and companions flying ``seed`` (from /proc)."""
    found = []
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            args = cmdline.read_bytes().split(b"\0")
        except OSError:
            continue
        text = [a.decode(errors="replace") for a in args]
        if ("sim_bridge" in text or "companion" in text) and "--seed" in text:
            if text[text.index("--seed") + 1] == str(seed):
                found.append(" ".join(text))
    return found


def _ray_cluster_processes() -> list[str]:
    """Command lines of Ray cluster daemons (raylet, GCS) still alive on this machine."""
    found = []
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            text = cmdline.read_bytes().decode(errors="replace")
        except OSError:
            continue
        if "raylet" in text or "gcs_server" in text:
            found.append(text.replace("\0", " ")[:200])
    return found


def test_ctrl_c_cancels_ray_flights_and_leaves_no_process(tmp_path):
    seed = 987_650 + os.getpid() % 100  # marks this test's bridges and companions
    script = textwrap.dedent(f"""
        import faulthandler, os, signal
        # A driver started from a terminal raises KeyboardInterrupt on SIGINT. One started
        # by a test run in the background (`make test &` in a script, no job control)
        # inherits SIGINT ignored, which Python keeps: Ctrl-C would never reach it. Be the
        # terminal's driver whatever ran the tests.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        faulthandler.register(signal.SIGUSR1, all_threads=True)  # stacks, if it hangs
        os.chdir({str(REPO)!r})
        from training.experiments.evaluate import evaluation_specs, run_many
        from training.experiments.executors import ExecutorConfig
        specs = evaluation_specs(pilot="expert", task="task1", out_dir={str(tmp_path)!r},
                                 runs=2, seed0={seed}, laps=9)
        run_many(specs, progress=False, executor=ExecutorConfig(kind="ray"))
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)  # fmt: skip
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and len(_flight_processes(seed)) < 2:
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.5)
    assert _flight_processes(seed), "the flights never started"
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=120)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGUSR1)  # its threads' stacks, into its stderr
        time.sleep(2)
        daemons = _ray_cluster_processes()
        os.killpg(proc.pid, signal.SIGKILL)
        pytest.fail("the driver did not exit within 120 s of Ctrl-C; its stderr:\n"
                    + proc.communicate()[1][-3000:]
                    + "\nRay daemons alive before the kill: " + repr(daemons))  # fmt: skip
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and _flight_processes(seed):
        time.sleep(0.5)
    assert _flight_processes(seed) == []
    assert proc.returncode != 0  # interrupted, not finished


def test_a_tiny_study_gives_the_same_results_on_ray(tmp_path, embedded_ray, monkeypatch):
    """The study's demonstrations, its dataset + training jobs (files shipped out and
    back, absolute paths) and its flights on Ray give the local executor's results."""
    from common.jsonio import read_json
    from training.experiments.demo_config import EvalTaskConfig
    from training.experiments.study import StudyDir, run_study
    from training.experiments.study_config import Recipe, StudyConfig

    monkeypatch.chdir(REPO)
    base = StudyConfig(sets=1, runs_per_task=1, demo_flights=1, demo_laps_per_flight=1,
                       eval_tasks=(EvalTaskConfig("task3", waypoints=2),), seed_range="dev",
                       recipes=(Recipe("paper", epochs=2),))  # fmt: skip
    out = {}
    for kind in ("local", "ray"):
        cfg = replace(base, executor=ExecutorConfig(kind=kind))
        root = tmp_path / kind
        run_study(cfg, root, ["demos", "train", "eval"], f"test {kind}")
        out[kind] = read_json(StudyDir(root).flights)["flights"]
        sd = StudyDir(root)
        assert sd.policy(cfg.recipes[0], 0).is_file()
    (a,), (b,) = out["local"], out["ray"]
    assert {k: a.get(k) for k in SAME} == {k: b.get(k) for k in SAME}
    files = {kind: sorted(p.relative_to(tmp_path / kind).as_posix()
                          for p in (tmp_path / kind / "paper").rglob("*")) for kind in out}  # fmt: skip
    assert files["local"] == files["ray"]


def test_ray_is_imported_only_when_asked_for():
    code = ("import sys, training.experiments.study, training.experiments.demo, "
            "training.experiments.evaluate; from training.experiments.executors import "
            "make_executor; make_executor(); assert 'ray' not in sys.modules, 'ray imported'")  # fmt: skip
    r = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_the_local_pool_runs_from_a_script_on_stdin(tmp_path):
    """A driver with no file (a script piped to python, a notebook) can use the local
    pool: its workers are not started by re-importing ``__main__`` from a path."""
    code = textwrap.dedent(f"""
        import sys
        from training.experiments.executors import CommandJob, LocalExecutor
        jobs = [CommandJob([[sys.executable, "-c", "print({{i}})".format(i=i)]],
                           r"{tmp_path}/j%d.log" % i) for i in range(2)]
        res = LocalExecutor(2).commands(jobs, desc="t", progress=False, on_result=None)
        assert [r.code for r in res] == [0, 0], res
    """)  # fmt: skip
    r = subprocess.run([sys.executable, "-"], input=code, cwd=REPO, capture_output=True,
                       text=True, timeout=120)  # fmt: skip
    assert r.returncode == 0, r.stderr[-3000:]
    assert (tmp_path / "j1.log").read_text().strip().endswith("1")


def test_workers_come_from_a_fork_server_beside_a_live_ray_driver(monkeypatch):
    import types

    from training.experiments.executors import _mp_context

    assert _mp_context().get_start_method() != "forkserver"
    fake = types.SimpleNamespace(is_initialized=lambda: True)
    monkeypatch.setitem(sys.modules, "ray", fake)
    assert _mp_context().get_start_method() == "forkserver"
    fake.is_initialized = lambda: False
    assert _mp_context().get_start_method() != "forkserver"
