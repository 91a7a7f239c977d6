"""Typed configs of the training stages (loaded with ``common.config``).

``DatasetConfig``  configs/train/preprocess.yaml: tlog -> samples, mirror, resample
``TrainConfig``    configs/train/paper.yaml: split, input noise, model, optimiser

Every preprocessing step (SPEC.md section 4) and every training choice
(section 5) is a field here, so ablations are config edits, not code edits.
Unknown keys are rejected with the file and key named (``common.config``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from common.config import from_dict, load_config
from flightmath.delay import check_delay
from flightmath.estimation import EstimatorConfig

# ---------------------------------------------------------------------------
# Dataset building and preprocessing
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class MirrorConfig:
    enabled: bool = True
    """Add the mirrored twin (SPEC.md section 4) of every kept sample."""


@dataclass(frozen=True)
class ResampleConfig:
    enabled: bool = True
    """Rebalance towards manoeuvres (SPEC.md section 4)."""
    threshold: float = 0.6
    """Samples with ||u|| > threshold are all kept (1, stick units)."""
    keep_fraction: float = 0.5
    """Fraction of the remaining samples kept, drawn uniformly without replacement."""
    seed: int = 0
    """Seed of the uniform draw."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.keep_fraction <= 1.0:
            raise ValueError(f"keep_fraction must be in [0, 1], got {self.keep_fraction}")


@dataclass(frozen=True)
class DatasetConfig:
    """How telemetry logs become (x, u) samples."""

    vehicle_system: int = 1
    """MAVLink system id of the vehicle; other sources are ignored."""
    vehicle_component: int = 1
    """MAVLink component id of the vehicle (MAV_COMP_ID_AUTOPILOT1)."""
    labels: Literal["rc", "shadow", "auto"] = "rc"
    """Where a frame's label comes from: ``rc`` the stick the vehicle reported in
    RC_CHANNELS (the pilot who flew), ``shadow`` the DEBUG_VECT SHADOW a shadow pilot sent
    for that very frame (DAgger relabelling; ``label_lag_frames`` does not apply), ``auto``
    shadow labels in segments that have them and rc in the others (DAgger aggregates)."""
    shadow_manual_sysid: int | None = None
    """A person as the shadow pilot: MANUAL_CONTROL from this system id (a ground station
    whose MAVLink system id the vehicle does not obey, e.g. 254) is read as shadow labels,
    each for the frame during which it arrived (docs/training.md, "DAgger"); None: off."""
    label_lag_frames: int = 1
    """Label of x_k: the n-th RC_CHANNELS with time_boot_ms > t_k (n >= 1); 0 = the
    last one at or before t_k. 1 is right for the bridge (docs/ARCHITECTURE.md)."""
    max_label_gap_s: float = 0.25
    """Drop a sample whose label is further than this from its frame, s."""
    perception_delay_s: float = 0.0
    """Pair each label with the state of ``perception_delay_s`` earlier (``flightmath.delay``:
    the latest frame at or before t - delay) instead of its own frame's, for a policy that
    flies with the same delay (it is written into the checkpoint and the policy file, and the
    companion feeds the network that old a state): the pilot's reaction time (issue 19,
    docs/likeness.md). Applies to RC and shadow labels alike; 0 = off (the paper)."""
    perception_delay_interpolated: bool = False
    """With ``perception_delay_s``: the state of t - delay interpolated between the two frames
    around it (``flightmath.delay.interpolated_rows``), for a delay that is not a whole number
    of frames (0.25 s at 10 Hz; docs/likeness.md, "A delay between two frames"), instead of
    the latest frame at or before it. Written into the checkpoint and the policy file."""
    previous_stick: bool = False
    """Append the stick being flown when each frame was observed (the last RC_CHANNELS at or
    before the frame, within ``max_label_gap_s``) to its state: 15 inputs, feature spec
    ``flightmath.features.FEATURE_VERSION_PREVIOUS_STICK``. A frame with no such report is
    dropped (counted as ``no_previous_stick``). The companion then feeds the policy its own
    last command (issue 19, "state that carries the pilot's dynamics"; a departure from the
    paper, docs/likeness.md). False = the paper's 12-D state."""
    reset_backjump_s: float = 0.0
    """ATTITUDE time_boot_ms going back by more than this starts a new segment (an episode
    reset, as the companion sees it); a smaller step back is dropped as out of order, s."""
    pwm_valid_us: tuple[int, int] = (800, 2200)
    """RC_CHANNELS values outside this range (0, 65535 = unused) make a label invalid, us."""
    estimator: EstimatorConfig = EstimatorConfig()
    """Position filter; must match the companion's for identical features."""
    mirror: MirrorConfig = MirrorConfig()
    """Mirror augmentation."""
    resample: ResampleConfig = ResampleConfig()
    """Resampling by stick magnitude."""

    def __post_init__(self) -> None:
        if self.label_lag_frames < 0:
            raise ValueError(f"label_lag_frames must be >= 0, got {self.label_lag_frames}")
        if self.max_label_gap_s <= 0:
            raise ValueError(f"max_label_gap_s must be > 0, got {self.max_label_gap_s}")
        check_delay(self.perception_delay_s)
        if self.perception_delay_interpolated and not self.perception_delay_s:
            raise ValueError("perception_delay_interpolated needs perception_delay_s > 0")


# ---------------------------------------------------------------------------
# Training
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class ModelConfig:
    """The policy network (SPEC.md section 5)."""

    hidden: tuple[int, ...] = (20, 20, 20, 20)
    """Width of each hidden layer (number of layers = length)."""
    activation: Literal["tanh", "relu"] = "tanh"
    """Hidden-layer activation."""
    output: Literal["clip", "tanh", "linear"] = "clip"
    """Output bound: clip to [-1, 1] at inference (trained on the raw output), tanh, or none."""
    init: Literal["xavier_uniform", "xavier_normal"] = "xavier_uniform"
    """Weight initialisation (biases start at zero)."""
    init_gain: float = 1.0
    """Gain of the Xavier initialisation."""
    standardize: bool = True
    """Standardise inputs with the training split's mean and std (kept in the checkpoint)."""
    clip_inputs: bool = False
    """Clip each input to the training split's range at inference (kept in the checkpoint;
    the paper does not say: off in paper.yaml)."""
    members: int = 1
    """Ensemble size: independently initialised networks trained on the same split, each
    with its own batch order and input noise, averaged at inference (1: one network, the
    paper; docs/training.md, "Ensembles")."""

    def __post_init__(self) -> None:
        if not self.hidden or any(h < 1 for h in self.hidden):
            raise ValueError(f"hidden widths must be >= 1, got {list(self.hidden)}")
        if self.members < 1:
            raise ValueError(f"members must be >= 1, got {self.members}")


@dataclass(frozen=True)
class SplitConfig:
    mode: Literal["random", "lap", "none"] = "random"
    """random (the paper), lap (whole laps held out: no 10 Hz neighbours across the
    split), or none (train on everything)."""
    train_fraction: float = 0.8
    """Share of the samples in the training split."""

    def __post_init__(self) -> None:
        if not 0.0 < self.train_fraction <= 1.0:
            raise ValueError(f"train_fraction must be in (0, 1], got {self.train_fraction}")


@dataclass(frozen=True)
class NoiseConfig:
    enabled: bool = True
    """Gaussian input noise at training time (SPEC.md section 5)."""
    scale: float = 0.05
    """x~_k = x_k + scale * sigma_k * eps; the paper's 1/20."""


@dataclass(frozen=True)
class OptimConfig:
    lr: float = 0.01
    """Learning rate of epoch 1."""
    lr_decay: float = 0.98
    """lr(epoch) = lr * lr_decay^(epoch - 1)."""
    beta1: float = 0.9
    """Adam beta1."""
    beta2: float = 0.999
    """Adam beta2."""
    eps: float = 1e-8
    """Adam epsilon."""
    weight_decay: float = 0.0
    """L2 penalty added to the gradient (0: no regularisation, as in the paper)."""


@dataclass(frozen=True)
class ReplayConfig:
    """Replay of the source data while fine-tuning (docs/training.md, "Retrain for a new
    aircraft"): rows of the base policy's own dataset mixed into every epoch."""

    data: str | None = None
    """The source dataset (DATA.npz the base policy learned from, e.g. the F-16's); its kept
    rows are standardised with the base checkpoint's normalisation, like the new data."""
    fraction: float = 0.0
    """Share of each epoch's training rows drawn from ``data``: with N new training rows an
    epoch holds round(N F / (1 - F)) source rows, drawn afresh each epoch (without
    replacement while the source has enough rows). 0: off."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.fraction < 1.0:
            raise ValueError(f"replay.fraction must be in [0, 1), got {self.fraction}")


@dataclass(frozen=True)
class FinetuneConfig:
    """The levers of ``training finetune`` (issue 20); all off by default, and with all off
    fine-tuning is bit for bit what it was without them. ``train`` refuses them."""

    replay: ReplayConfig = ReplayConfig()
    """Replay of the source data."""
    anchor_l2sp: float = 0.0
    """L2-SP (Li et al., ICML 2018): alpha of the penalty alpha/2 * sum ||w - w_base||^2
    over the trained weights and biases, added to each batch's loss; 0: off."""
    lr_scale: float = 1.0
    """Every epoch's learning rate times this (a lower rate keeps closer to the base)."""

    def __post_init__(self) -> None:
        if not self.anchor_l2sp >= 0.0:
            raise ValueError(f"anchor_l2sp must be >= 0, got {self.anchor_l2sp}")
        if not self.lr_scale > 0.0:
            raise ValueError(f"lr_scale must be > 0, got {self.lr_scale}")

    @property
    def active(self) -> list[str]:
        """The levers that are on, by config key."""
        on = []
        if self.replay.fraction > 0 or self.replay.data is not None:
            on.append("finetune.replay")
        if self.anchor_l2sp:
            on.append("finetune.anchor_l2sp")
        if self.lr_scale != 1.0:
            on.append("finetune.lr_scale")
        return on


@dataclass(frozen=True)
class TrainConfig:
    """One training run."""

    model: ModelConfig = ModelConfig()
    """Network architecture."""
    loss: Literal["mae", "mse"] = "mae"
    """Mean absolute error (the paper) or mean squared error."""
    optim: OptimConfig = OptimConfig()
    """Adam and the learning-rate schedule."""
    epochs: int = 100
    """Number of passes over the training split."""
    batch_size: int = 16
    """Samples per optimiser step."""
    split: SplitConfig = SplitConfig()
    """Train/validation split."""
    noise: NoiseConfig = NoiseConfig()
    """Training-time input noise."""
    seed: int = 0
    """Seeds the split, the initial weights, the batch order and the noise."""
    threads: int = 1
    """torch CPU threads (1 is fastest for this tiny network and keeps runs repeatable)."""
    engine: Literal["fast", "autograd"] = "fast"
    """fast: hand-written backward pass and Adam on one flat tensor (same maths,
    ~3x faster); autograd: torch.autograd + torch.optim.Adam (the reference)."""
    freeze_all_but_last: int | None = None
    """Fine-tuning: train only the last k linear layers (None: the whole network)."""
    finetune: FinetuneConfig = FinetuneConfig()
    """Fine-tuning levers: replay of the source data, L2-SP anchoring, learning-rate scale."""
    extra: dict = field(default_factory=dict)
    """Free-form notes recorded in the checkpoint."""

    def __post_init__(self) -> None:
        if self.epochs < 0:
            raise ValueError(f"epochs must be >= 0, got {self.epochs}")
        if self.batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {self.batch_size}")
        if self.threads < 1:
            raise ValueError(f"threads must be >= 1, got {self.threads}")
        if self.freeze_all_but_last is not None and self.freeze_all_but_last < 1:
            raise ValueError(f"freeze_all_but_last must be >= 1, got {self.freeze_all_but_last}")


def load_dataset_config(path: str | None, overrides: dict | None = None) -> DatasetConfig:
    if path is None:
        return from_dict(DatasetConfig, overrides or {}, source="<defaults>")
    return load_config(DatasetConfig, path, overrides)


def load_train_config(path: str | None, overrides: dict | None = None) -> TrainConfig:
    if path is None:
        return from_dict(TrainConfig, overrides or {}, source="<defaults>")
    return load_config(TrainConfig, path, overrides)
