"""imitation's BC and DAgger (baselines/) end to end, in their own environment.

The baseline code runs in ``.venv-baselines`` (``make baselines``), so these tests start it
there as a subprocess, on a tiny dataset built from a synthetic tlog (``training.synthlog``),
and check what it wrote with the main environment's loaders: the policy file the companion
flies gives the torch policy's deterministic actions. Skipped, with the reason, where the
baselines environment does not exist.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
BASELINES_PY = REPO / ".venv-baselines" / "bin" / "python"
if not BASELINES_PY.is_file():
    pytest.skip(
        f"{BASELINES_PY} does not exist (make baselines creates it)", allow_module_level=True
    )
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from common.policy_file import load_policy_file  # noqa: E402
from common.trackfile import load_track  # noqa: E402
from companion.policies import BCPolicy  # noqa: E402
from training.config import DatasetConfig  # noqa: E402
from training.datafile import save_dataset  # noqa: E402
from training.dataset import build_dataset  # noqa: E402
from training.synthlog import write_synthetic_log  # noqa: E402

pytestmark = pytest.mark.slow
TIMEOUT_S = 900  # imports alone take half a minute on a loaded 2-core machine

#: Run in .venv-baselines: the torch policy's deterministic actions on the given inputs, and
#: a second policy (ReLU, one hidden layer) exported and evaluated both ways.
TORCH_SIDE = """
import sys
import numpy as np, torch
from stable_baselines3.common.policies import ActorCriticPolicy
from baselines.imitation_bc import load_sb3
from baselines.sb3_export import export_policy
from envs.spaces import action_space, observation_space
x = np.load(sys.argv[2])
policy = load_sb3(sys.argv[1])
u, _ = policy.predict(x, deterministic=True)
torch.manual_seed(0)
relu = ActorCriticPolicy(observation_space(), action_space(), lambda _: 1e-3,
                         net_arch=[16], activation_fn=torch.nn.ReLU)
export_policy(relu, sys.argv[4], meta={"trainer": "test"})
v, _ = relu.predict(x, deterministic=True)
np.savez(sys.argv[3], u=u, v=v)
"""


def baseline(*args: str, module: str = "baselines.imitation_bc") -> subprocess.CompletedProcess:
    return subprocess.run([str(BASELINES_PY), "-m", module, *args], cwd=REPO, text=True,
                          capture_output=True, timeout=TIMEOUT_S)  # fmt: skip


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    """Two flights of a toy aircraft on task 1, 30 s and 20 s: about 500 labelled frames."""
    track, origin = load_track(REPO / "configs" / "tracks" / "task1.yaml")
    folder = tmp_path_factory.mktemp("baselines")
    tlog = folder / "synth.tlog"
    write_synthetic_log(tlog, track, origin, episode_s=(30.0, 20.0), rng=np.random.default_rng(2))
    columns, meta = build_dataset([tlog], DatasetConfig(), progress=False)
    return save_dataset(folder / "data.npz", columns, meta), columns


def test_bc_trains_and_exports_the_torch_policys_actions(data, tmp_path):
    path, columns = data
    out = tmp_path / "bc.policy.npz"
    res = baseline("bc", str(path), "--out", str(out), "--epochs", "1", "--seed", "3")
    assert res.returncode == 0, res.stderr[-3000:]
    # everything written whole, nothing left over
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "bc.imitation", "bc.policy.npz", "bc.sb3.pt", "bc.train.json"]  # fmt: skip
    result = json.loads((tmp_path / "bc.train.json").read_text())
    assert result["algorithm"] == "imitation BC"
    assert result["policy_class"] == "FeedForward32Policy"
    assert result["n_epochs"] == 1 and result["train_wall_s"] > 0
    assert (
        result["data"]["transitions"]
        == int((~columns["mirrored"]).sum()) - result["data"]["flights"]
    )
    net, meta = load_policy_file(out)
    assert (net.n_inputs, net.n_outputs, net.activation, net.output) == (12, 3, "tanh", "clip")
    assert [w.shape for w in net.weights] == [(32, 12), (32, 32), (3, 32)]
    assert meta["trainer"] == "imitation BC"
    BCPolicy(out)  # the companion's loader takes it

    # the numpy policy the companion flies = the torch policy's deterministic action
    rng = np.random.default_rng(0)
    spread = np.array([0.5, 0.5, 3, 3, 3, 1, 1, 1, 1, 1, 1, 0])  # inside the state's bounds
    states = rng.uniform(-1.0, 1.0, (200, 12)) * spread
    states[:, 11] = rng.uniform(0.0, 3.0, 200)
    x = np.concatenate([columns["x"][::7], states]).astype(np.float32)
    np.save(tmp_path / "x.npy", x)
    script = tmp_path / "torch_side.py"
    script.write_text(TORCH_SIDE)
    relu_out = tmp_path / "relu.policy.npz"
    res = subprocess.run([str(BASELINES_PY), str(script), str(tmp_path / "bc.sb3.pt"),
                          str(tmp_path / "x.npy"), str(tmp_path / "u.npz"), str(relu_out)],
                         cwd=REPO, text=True, capture_output=True, timeout=TIMEOUT_S,
                         env={**os.environ, "PYTHONPATH": str(REPO)})  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    with np.load(tmp_path / "u.npz") as z:
        u_torch, v_torch = z["u"], z["v"]
    assert np.abs(u_torch).max() > 0  # a trained network, not zeros
    np.testing.assert_allclose(net(x.astype(float)), u_torch, atol=2e-5)
    relu, _ = load_policy_file(relu_out)
    assert relu.activation == "relu" and len(relu.weights) == 2
    np.testing.assert_allclose(relu(x.astype(float)), v_torch, atol=2e-5)


def test_dagger_round_with_bcpilots_expert(data, tmp_path):
    path, _ = data
    out = tmp_path / "dagger.policy.npz"
    res = baseline("dagger", str(path), "--out", str(out), "--rounds", "1", "--max-steps", "30",
                   "--min-episodes", "1", "--min-timesteps", "30", "--epochs", "1", "--seed", "5")  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    result = json.loads((tmp_path / "dagger.train.json").read_text())
    (r0,) = result["rounds"]
    assert r0["beta"] == 1.0 and r0["episodes"] >= 1 and r0["steps"] >= 30
    assert result["beta_schedule"] == "LinearBetaSchedule(1)"
    assert not [
        p for p in (tmp_path / "dagger.imitation").iterdir() if p.name.startswith("dagger-")
    ]
    BCPolicy(out)


def test_bad_input_is_a_clear_error(tmp_path):
    missing = tmp_path / "nope.npz"
    res = baseline("bc", str(missing), "--out", str(tmp_path / "p.policy.npz"), "--epochs", "1")
    assert res.returncode == 1
    assert str(missing) in res.stderr
    assert not (tmp_path / "p.policy.npz").exists()
