"""One Policy protocol and the simple policies (STYLE.md item 4).

A policy sees one ``flightmath.pipeline.Frame`` per telemetry frame (10 Hz)
and returns u = [aileron, elevator, rudder] in [-1, 1] (SPEC.md section 2).
The companion never trusts the output: ``companion.safety`` replaces a bad
action by neutral and counts it.

A policy file may carry a **sampling** record (``meta["sampling"]``, written by
``python -m training export --stick-noise DATA.npz`` / ``--member-per-segment``;
docs/likeness.md): instead of the deterministic ensemble mean, the clone then flies

- ``member: per_segment``: one ensemble member, drawn afresh at every waypoint switch
  (each member is one plausible pilot; the mean of five is none of them), and/or
- ``noise: {kind: ar1, rho, sigma, scale[, offset]}``: stick noise with the texture of the expert's
  residuals, an AR(1) process per axis (``StickNoise``) fitted to the expert's
  demonstrations minus the policy's own answer on them (``flightmath.behaviour.fit_ar1``);
  ``offset``, where present, is the policy's mean residual, added to every frame, or
  ``noise: {kind: ar1_state, rho, sigma, scale, state[, offset]}``: the same process with unit
  size, times a size that follows the state the network answered (``StateStickNoise``:
  ``state`` is a ``flightmath.noise_scale.LogVarianceModel`` record fitted by likelihood to
  the same residuals; rho is the residual's over that size), and/or
- ``delay: {kind: uniform, range_s: [lo, hi]}``: the network sees, at every frame, the state of
  a delay drawn afresh in that range (``flightmath.delay.JitteredDelayLine``: the frame nearest
  t - delay, the expert's own rule), instead of its trained ``perception_delay_s`` every
  frame; the range must contain the trained delay, and/or
- ``hand: {kind: first_order, lag_s}``: the network's answer is the stick the clone wants, and
  what it flies follows it with a first-order lag (``flightmath.hand.HandLag``, the synthetic
  expert's own hand rule), before the noise is added, as the expert's tremor is added to the
  stick its hand holds. It draws nothing: a file with only a hand flies deterministically.

Every draw comes from a generator spawned at ``reset`` from the companion's (``--seed``):
the same seed gives the same flight. A file without the record (every file written before
it existed, and the default recipe's) flies the mean, as before.

A policy file whose feature spec is the state with the previous stick
(``flightmath.features.FEATURE_VERSION_PREVIOUS_STICK``, a dataset built with
``previous_stick``) is fed [x_t, its own last command] (15 inputs): the command after the
companion's rule for a bad output (neutral) and the [-1, 1] bound, i.e. the stick the vehicle
flies and reports in RC_CHANNELS, which is what the training rows carry (to the PWM's whole
microsecond); neutral at the start of an episode, as the vehicle's sticks are.

A policy file may also carry ``meta["perception_delay_s"]`` (a network trained on labels
paired with older states, ``DatasetConfig.perception_delay_s``): the network is then fed the
state of that long ago (``flightmath.delay.DelayLine``), the pilot's reaction time. Without
the key, the current state. With ``meta["perception_delay_interpolated"]`` as well, the state
of that long ago interpolated between the two frames around it
(``flightmath.delay.InterpolatedDelayLine``, not across a waypoint switch), as the dataset
paired it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from common.errors import CheckpointError, ConfigError
from common.policy_file import load_policy_file
from companion.safety import ActionCounters, sanitize_action
from flightmath.delay import DelayLine, InterpolatedDelayLine, JitteredDelayLine, check_delay
from flightmath.features import (
    FEATURE_NAMES,
    N_ACTIONS,
    n_inputs,
    uses_previous_stick,
    with_previous_stick,
)
from flightmath.hand import HandLag, check_lag
from flightmath.mlp import NumpyMLP
from flightmath.noise_scale import LogVarianceModel
from flightmath.pipeline import Frame
from flightmath.tracks import Track

NEUTRAL = np.zeros(N_ACTIONS)
#: The sampling record a policy file may carry (``meta["sampling"]["version"]``).
SAMPLING_VERSION = 1
MEMBER_MODES = ("mean", "per_segment")
#: ``ar1``: one size per axis; ``ar1_state``: a size that follows the state.
NOISE_KINDS = ("ar1", "ar1_state")


@runtime_checkable
class Policy(Protocol):
    """act(frame) -> u. ``reset`` starts an episode on ``track`` with an explicit generator."""

    name: str

    def reset(self, track: Track, *, rng: np.random.Generator) -> None: ...

    def act(self, frame: Frame) -> np.ndarray: ...


class NeutralPolicy:
    """Centred sticks. Also the failsafe."""

    name = "neutral"

    def reset(self, track: Track, *, rng: np.random.Generator) -> None:
        pass

    def act(self, frame: Frame) -> np.ndarray:
        return NEUTRAL.copy()


class StickNoise:
    """AR(1) stick noise per axis: n_k = rho n_(k-1) + sqrt(1 - rho^2) s e_k with
    s = scale * sigma (the stationary std; scale one value or one per axis), e_k ~ N(0, 1); n_0 is drawn from the stationary
    law, so the noise has the same texture from the first frame. ``offset`` (not scaled) is
    added to every frame: the policy's mean residual, where the record carries one."""

    def __init__(self, rho, sigma, scale=1.0, offset=None) -> None:
        self.rho = np.asarray(rho, dtype=float)
        scale = np.asarray(scale, dtype=float)  # one value, or one per axis
        if scale.shape not in ((), (N_ACTIONS,)):
            raise ValueError(f"scale must be one value or {N_ACTIONS}, got {scale.tolist()}")
        self.sigma = scale * np.asarray(sigma, dtype=float)
        self.offset = np.zeros(N_ACTIONS) if offset is None else np.asarray(offset, dtype=float)
        shapes = {self.rho.shape, self.sigma.shape, self.offset.shape}
        if shapes != {(N_ACTIONS,)} or not np.all(np.isfinite(self.offset)):
            raise ValueError(f"rho, sigma and offset need {N_ACTIONS} finite values each")
        if not (np.all(np.abs(self.rho) < 1) and np.all(self.sigma >= 0)):
            raise ValueError("AR(1) noise needs |rho| < 1 and sigma * scale >= 0")
        self._innov = self.sigma * np.sqrt(1.0 - self.rho**2)
        self._rng = np.random.default_rng(0)
        self._n = np.zeros(N_ACTIONS)

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._n = self.sigma * rng.standard_normal(N_ACTIONS)

    def step(self, x: np.ndarray | None = None) -> np.ndarray:
        """The noise of this frame (advances the process one frame); ``x``, the state the
        network answered, is what ``StateStickNoise`` sizes its noise by."""
        n = self._n
        self._n = self.rho * n + self._innov * self._rng.standard_normal(N_ACTIONS)
        return n + self.offset


class StateStickNoise(StickNoise):
    """AR(1) noise whose size follows the state (``flightmath.noise_scale``): a unit AR(1)
    process n_k (the same law with sigma = 1) times scale * sigma(x_k), x_k the state the
    network answered this frame, plus the offset."""

    def __init__(self, rho, state: LogVarianceModel, scale=1.0, offset=None) -> None:
        super().__init__(rho, np.ones(N_ACTIONS), scale, offset)
        if state.intercept.shape != (N_ACTIONS,):
            raise ValueError(f"the state model sizes {state.intercept.shape[0]} axes, not "
                             f"{N_ACTIONS}")  # fmt: skip
        self.state = state

    def step(self, x: np.ndarray | None = None) -> np.ndarray:
        if x is None:
            raise ValueError("StateStickNoise.step needs the state the network answered")
        n = self._n
        self._n = self.rho * n + self._innov * self._rng.standard_normal(N_ACTIONS)
        return self.state.sigma(x) * n + self.offset


class BCPolicy:
    """A behaviour-cloned network exported by training, run in plain numpy.

    Refuses a file whose feature spec differs from this runtime's (the error
    names the difference) or whose network does not map its spec's inputs (12, or 15 with
    the previous stick) -> 3. A file with a sampling record flies as it says (module
    docstring); an unknown record is refused.
    """

    name = "bc"

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.net, self.meta = load_policy_file(self.path)
        spec = self.meta["feature_spec"]
        self.previous_stick = uses_previous_stick(spec)
        want = n_inputs(spec)
        if self.net.n_inputs != want or self.net.n_outputs != N_ACTIONS:
            raise CheckpointError(
                f"{self.path}: network maps {self.net.n_inputs} -> {self.net.n_outputs}, "
                f"its feature spec ({spec.get('version')}) needs {want} -> {N_ACTIONS}"
            )
        self._prev = NEUTRAL.copy()
        self.member_mode, self.noise, self._members, self.hand = "mean", None, None, None
        try:  # the state the network was trained to answer: that long ago (flightmath.delay)
            delay = check_delay(self.meta.get("perception_delay_s", 0.0))
        except (TypeError, ValueError) as exc:
            raise CheckpointError(f"{self.path}: perception_delay_s: {exc}") from exc
        self.perception_delay_s = delay
        self.delay_interpolated = self.meta.get("perception_delay_interpolated", False)
        if self.delay_interpolated not in (False, True) or (self.delay_interpolated and not delay):
            raise CheckpointError(f"{self.path}: perception_delay_interpolated must be true or "
                                  "false, and true only with a perception delay")  # fmt: skip
        if self.delay_interpolated:
            roll_n = FEATURE_NAMES.index("roll_n")
            self._delay = InterpolatedDelayLine(delay, wrap_turns=(roll_n,))
        else:
            self._delay = DelayLine(delay) if delay else None
        sampling = self.meta.get("sampling")
        if sampling is not None:
            self._read_sampling(sampling)
        self._rng = np.random.default_rng(0)
        self._member = 0
        self._member_k: int | None = None

    def _read_sampling(self, s) -> None:
        where = f"{self.path}: sampling record {s!r}"
        if not isinstance(s, dict) or s.get("version") != SAMPLING_VERSION:
            raise CheckpointError(f"{where}: this runtime reads version {SAMPLING_VERSION}")
        unknown = set(s) - {"version", "member", "noise", "delay", "hand"}
        if unknown or s.get("member", "mean") not in MEMBER_MODES:
            raise CheckpointError(f"{where}: unknown keys {sorted(unknown)} or member mode "
                                  f"(known: {', '.join(MEMBER_MODES)})")  # fmt: skip
        self.member_mode = s.get("member", "mean")
        if self.member_mode == "per_segment":
            if self.net.members < 2:
                raise CheckpointError(f"{where}: member per_segment needs an ensemble")
            self._members = [member_net(self.net, m) for m in range(self.net.members)]
        noise = s.get("noise")
        if noise is not None:
            if not isinstance(noise, dict) or noise.get("kind") not in NOISE_KINDS:
                raise CheckpointError(f"{where}: noise kind must be one of "
                                      f"{', '.join(NOISE_KINDS)}")  # fmt: skip
            try:
                if noise["kind"] == "ar1":
                    self.noise = StickNoise(noise["rho"], noise["sigma"],
                                            noise.get("scale", 1.0), noise.get("offset"))  # fmt: skip
                else:
                    state = LogVarianceModel.from_record(noise["state"])
                    if state.n_inputs != self.net.n_inputs:
                        raise ValueError(f"its state model reads {state.n_inputs} inputs, the "
                                         f"network {self.net.n_inputs}")  # fmt: skip
                    self.noise = StateStickNoise(noise["rho"], state, noise.get("scale", 1.0),
                                                 noise.get("offset"))  # fmt: skip
            except (KeyError, TypeError, ValueError) as exc:
                raise CheckpointError(f"{where}: bad AR(1) noise: {exc}") from exc
        delay = s.get("delay")
        if delay is not None:
            if not isinstance(delay, dict) or delay.get("kind") != "uniform" or set(delay) != {
                "kind", "range_s"}:  # fmt: skip
                raise CheckpointError(
                    f"{where}: delay must be {{kind: uniform, range_s: [lo, hi]}}"
                )
            if self.delay_interpolated:
                raise CheckpointError(f"{where}: a delay range is not flown with a delay "
                                      "between two frames")  # fmt: skip
            try:
                self._delay = JitteredDelayLine(delay["range_s"], self.perception_delay_s)
            except ValueError as exc:
                raise CheckpointError(f"{where}: {exc}") from exc
        hand = s.get("hand")
        if hand is not None:
            if not isinstance(hand, dict) or hand.get("kind") != "first_order" or set(hand) != {
                "kind", "lag_s"}:  # fmt: skip
                raise CheckpointError(f"{where}: hand must be {{kind: first_order, lag_s: S}}")
            try:
                self.hand = HandLag(check_lag(hand["lag_s"]), N_ACTIONS)
            except ValueError as exc:
                raise CheckpointError(f"{where}: {exc}") from exc
        if self.samples or self.hand is not None:
            self.name = "bc-sampling"

    @property
    def samples(self) -> bool:
        """Whether this policy draws (a sampling record), or flies the deterministic mean."""
        return (
            self.member_mode != "mean"
            or self.noise is not None
            or isinstance(self._delay, JitteredDelayLine)
        )

    def reset(self, track: Track, *, rng: np.random.Generator) -> None:
        self._member_k = None
        self._prev = NEUTRAL.copy()
        if self._delay is not None:
            self._delay.reset()
        if self.hand is not None:
            self.hand.reset()
        if self.samples:  # the mean policy draws nothing: the companion's stream is untouched
            self._rng = np.random.default_rng(rng.integers(2**63))
            if self.noise is not None:
                self.noise.reset(np.random.default_rng(self._rng.integers(2**63)))
            if isinstance(self._delay, JitteredDelayLine):  # after the noise: its draws stay
                self._delay.reset(np.random.default_rng(self._rng.integers(2**63)))

    def act(self, frame: Frame) -> np.ndarray:
        x = with_previous_stick(frame.x, self._prev) if self.previous_stick else frame.x
        if isinstance(self._delay, InterpolatedDelayLine):
            x = self._delay.push(frame.t_s, x, frame.waypoint_k)
        elif self._delay is not None:
            x = self._delay.push(frame.t_s, x)
        if self._members is not None:
            if frame.waypoint_k != self._member_k:  # a new segment: follow another member
                self._member_k = frame.waypoint_k
                self._member = int(self._rng.integers(len(self._members)))
            u = self._members[self._member](x)
        else:
            u = self.net(x)
        if self.hand is not None:  # the stick wanted -> the stick held
            u = self.hand.push(frame.t_s, u).copy()
        if self.noise is not None:
            u = np.clip(u + self.noise.step(x), -1.0, 1.0)
        if self.previous_stick:
            self._prev = flown_stick(u)
        return u


def flown_stick(u) -> np.ndarray:
    """The stick the companion sends for a policy output ``u`` (``companion.safety``'s rule:
    neutral for anything but three finite numbers, else ``u`` in [-1, 1])."""
    return np.array(sanitize_action(u, ActionCounters())[0], dtype=float)


def member_net(net: NumpyMLP, m: int) -> NumpyMLP:
    """Member ``m`` of an ensemble as a network of its own (same normalisation and range)."""
    std = 1.0 / net.input_inv_std
    return NumpyMLP([w[m] for w in net.weights], [b[m] for b in net.biases],
                    activation=net.activation, output=net.output, input_mean=net.input_mean,
                    input_std=std, input_range=net.input_range)  # fmt: skip


def policy_file_for(path: str) -> Path:
    """A policy file, or a training checkpoint MODEL.pt read as the export training wrote
    beside it (MODEL.policy.npz); a checkpoint without one is a clear error."""
    p = Path(path)
    if p.suffix != ".pt":
        return p
    export = p.with_name(p.stem + ".policy.npz")
    if not export.is_file():
        raise CheckpointError(
            f"{p} is a training checkpoint and {export.name} (its numpy export, which the "
            f"companion flies) is not beside it: run `python -m training export {p}`"
        )
    return export


def make_policy(spec: str, *, aircraft: str = "f16", expert_config: str | None = None) -> Policy:
    """``neutral``, ``expert[:OUTPUT][@PRACTICE]`` or ``bc:PATH`` -> a Policy
    (ConfigError/CheckpointError otherwise). OUTPUT says what the expert answers
    (``ExpertPilot.OUTPUTS``): ``act`` (its whole path: delay, hand lag, tremor; the
    default), ``no-tremor`` (delay and hand lag, the tremor drawn but not added) or
    ``decision`` (its noise-free decision on the frame itself); the variants exist for
    shadow labels (``--shadow expert:no-tremor``, docs/likeness.md). PRACTICE is a practice
    YAML (``configs/companion/expert_NAME.yaml``'s keys) or such a NAME that this expert
    flies instead of the aircraft's own: another pilot on the same aircraft (``training
    likeness-calibrate`` flies such variants)."""
    if spec == "neutral":
        return NeutralPolicy()
    head, at, practice = spec.partition("@")
    if head == "expert" or head.startswith("expert:"):
        from .pilots.expert import ExpertPilot, load_expert_config

        output = head.partition(":")[2] or "act"
        if output not in ExpertPilot.OUTPUTS:
            raise ConfigError(f"pilot {spec!r}: the expert's output is one of "
                              f"{', '.join(ExpertPilot.OUTPUTS)}")  # fmt: skip
        if at and not practice:
            raise ConfigError(f"pilot {spec!r}: 'expert@' needs a practice YAML or name after '@'")
        return ExpertPilot(load_expert_config(practice or expert_config or aircraft), output=output)
    if spec.startswith("bc:"):
        path = spec[3:]
        if not path:
            raise ConfigError("--pilot bc:PATH needs a policy file path after 'bc:'")
        return BCPolicy(policy_file_for(path))
    raise ConfigError(f"unknown pilot {spec!r}: use expert[:OUTPUT][@PRACTICE], neutral or bc:PATH")
