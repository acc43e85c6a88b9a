"""Typed, plain-data descriptions of an experiment.

These dataclasses are both the schema Hydra validates configs against
(registered in `navtuner_cli.config`) and the values the lower layers receive.
Nothing here imports Hydra: an `EpisodeSpec` can be rebuilt from a JSON dict in
any worker process, and its hash identifies the episode in the run ledger.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from typing import Any


@dataclass
class WorldSpec:
    name: str = "maze"  # maze | campus | sector | office | barn
    layout: int = 0  # maze wall configuration; 0 is the training maze
    size: float = 20.0  # maze side [m]
    block: float = 0.5  # wall block side [m]
    maze_cells: int = 7  # maze cells per side before upsampling to blocks
    holes: float | None = None  # fraction of interior wall blocks removed; None: from rho
    max_obstacles: int = 200  # the world's 100 % obstacle quantity
    data: str = ""  # data file of a fixed world (under conf/world/data), empty for maze
    resolution: float = 0.05  # occupancy grid / costmap resolution [m]
    # Which world of a multi-world data file (world=barn: BARN's 0-299); and, in every
    # world, the start pose's jitter drawn from the seed, uniform in +-start_jitter [m]
    # per axis and +-yaw_jitter [deg] (BARN's runs of one world; elsewhere the same
    # problem under a tiny perturbation). Added later: see ADDED_FIELDS.
    index: int = 0
    start_jitter: float = 0.0
    yaw_jitter: float = 0.0


@dataclass
class ObstacleSpec:
    count: int | None = None  # exact number requested; overrides `fraction`
    fraction: float = 0.0  # of the world's max_obstacles
    rho: float = 1.0  # minimum inter-obstacle distance [m] (uniform placement)
    placement: str = "uniform"  # uniform | nonuniform
    regions: int = 5  # nonuniform: regions per side (5 x 5)
    types: list[str] = field(default_factory=lambda: ["cylinder_r015"])
    strict: bool = False  # a shortfall is an error instead of placing fewer
    max_tries: int = 20000  # rejection-sampling budget (per region for nonuniform)
    clearance: float = 0.5  # keep-out radius around start and goal [m]


@dataclass
class RobotSpec:
    mode: str = "kinematic"  # kinematic | dynamic
    radius: float = 0.177  # Kobuki footprint radius [m]
    height: float = 0.4  # body height [m]
    max_v: float = 0.5  # [m/s]
    min_v: float = -0.1  # reverse limit [m/s]
    max_w: float = 1.5  # [rad/s]
    acc_v: float = 1.0  # [m/s^2]
    acc_w: float = 3.0  # [rad/s^2]
    dt: float = 0.02  # integration step [s]
    sensor_height: float = 0.3  # depth sensor height above the floor [m]
    # Dynamic mode only (Kobuki base).
    wheel_radius: float = 0.035  # [m]
    wheel_separation: float = 0.23  # [m]
    mass: float = 6.3  # whole robot [kg]


@dataclass
class SensorSpec:
    fov_deg: float = 60.0  # horizontal field of view [deg]
    rays: int = 128  # columns of the depth scan
    range_min: float = 0.05  # [m]
    range_max: float = 5.5  # usable range [m]; rays without a return read range_max + 1
    clip: float = 8.0  # hard clip of the sensor [m]
    # compiled: planar rays against the solids' footprints (sim/raycast.py);
    # pybullet: pybullet's batch ray test on the world mesh (about 10x slower).
    raycast: str = "compiled"


@dataclass
class PlannerSpec:
    # The 7 tunable parameters (defaults DV, REFERENCE section 2).
    max_depth: float = 3.0
    planner_frequency: float = 1.0
    selection_cost_hysteresis: float = 0.7
    switching_blocking_period: float = 0.0
    selection_prefer_initial_plan: float = 0.95
    inflation_dist: float = 0.2
    feasibility_check_no_poses: int = 5
    # Fixed settings.
    min_obstacle_dist: float = 0.21  # [m]
    local_rate: float = 5.0  # local planning rate [Hz]
    egocircle_bins: int = 512
    goal_tolerance: float = 0.1  # [m]
    # egoTEB-style local planner internals (navtuner_cli/nav/local_planner.py).
    egocircle_points_per_bin: int = 3
    gap_max_width: float = 1.5707963267948966  # wider gaps are split [rad]
    band_spacing: float = 0.15  # pose spacing: TEB dt_ref 0.3 s at max_v [m]
    max_band_poses: int = 40
    optimisation_iterations: int = 6
    max_step: float = 0.25  # per-iteration pose displacement cap [m]
    weight_time: float = 1.0
    weight_obstacle: float = 50.0
    weight_inflation: float = 1.0
    weight_kinematics_nh: float = 2.0
    selection_obst_cost_scale: float = 100.0
    class_match_margin: int = 8  # bins
    hash_cell: float = 0.25  # obstacle lookup grid cell [m]
    costmap_inflation_radius: float = 0.5  # cost decays to zero at this distance [m]
    costmap_cost_scaling: float = 10.0  # exponential decay rate of the inflation cost [1/m]
    unreachable_end_penalty: float = (
        5.0  # cost-to-go allowance for a band ending on an inscribed cell [m]
    )
    static_in_egocircle: bool = True  # map obstacles near the robot join the egocircle
    turn_lookahead: float = 0.3  # band point that decides a turn in place [m]
    turn_speed_floor: float = 0.2  # fraction of max_v allowed at the full turn rate
    footprint_padding: float = 0.02  # added to the robot radius in the feasibility check [m]
    footprint_model: str = "point"  # point | circular: where TEB's obstacle distances start
    blocked_replan_range: float = (
        0.0  # a blockage this near on the path replans now [m]; -1: d_LA, 0: never
    )
    recovery_after: float = 1.0  # infeasible this long: rotate in place [s]
    recovery_turn_rate: float = 0.75  # [rad/s]
    recovery_speed: float = 0.1  # forward escape speed from an obstacle behind [m/s]


@dataclass
class SupervisedSpec:
    """Batch training of the classifier / regressor tuners."""

    epochs: int = 60
    lr: float = 1e-3
    optimizer: str = "adam"  # adam | sgd (the paper: SGD)
    momentum: float = 0.9  # sgd only
    weight_decay: float = 0.0
    batch_size: int = 128
    val_fraction: float = 0.2  # held-out share of the samples, split by `seed`
    # Early stopping: end training after `patience` epochs in a row without a validation
    # loss at least `min_delta` below the best so far (None: run all `epochs`). The kept
    # model is the epoch of lowest validation loss either way. Both fields came after
    # ledgers were keyed: see ADDED_FIELDS.
    patience: int | None = None
    min_delta: float = 0.0


@dataclass
class DQNSpec:
    """Branching Double-DQN training (REFERENCE sections 4 and 6)."""

    lr: float = 2e-3  # Adam learning rate, passed to the optimiser
    gamma: float = 0.99
    buffer_size: int = 50000  # replay capacity [transitions]
    batch_size: int = 128
    target_sync: int = 100  # gradient updates between target-network copies
    learning_starts: int = 500  # transitions stored before the first update
    train_every: int = 2  # environment steps per gradient update
    grad_clip: float = 10.0  # max global gradient norm
    huber_delta: float = 1.0
    n_step: int = 1  # rewards summed into one TD target (1: one-step Q-learning)
    reward_scale: float = 0.001  # rewards are multiplied by this inside the TD target
    eps_start: float = 1.0
    eps_end: float = 0.05
    eps_fraction: float = 0.5  # share of the training budget over which epsilon decays
    eps_schedule: str = "linear"  # linear | exponential
    rollouts: int = 1000  # training episodes in total
    warm_rollouts: int = 200  # init=warm: the first rollouts clone the best values
    checkpoint_every: int = 50  # rollouts between checkpoints
    actors: int = 2  # parallel rollout processes (1 = in the learner's process)
    episode_timeout: float = 600.0  # training episode time limit [s]
    no_progress_timeout: float = (
        60.0  # training rollouts end as `stuck` after this long without progress [s]
    )
    eval_every: int = 100  # rollouts between greedy-policy snapshots (0: none)
    eval_episodes: int = 50  # held-out training-distribution episodes per snapshot
    eval_seed_start: int = 90000  # their seeds: eval_seed_start .. + eval_episodes - 1
    # The training's seed (its rollouts' worlds, exploration, network initialisation);
    # None: the episode seed `seed`. A preset such as dqn_7d_s1 names its own, so that
    # the study trains one preset on several seeds. Added later: see ADDED_FIELDS.
    train_seed: int | None = None
    # The world indices the training runs in (BARN's training worlds): rollout i in
    # world_indices[i mod n], each greedy snapshot once in each of its first
    # eval_episodes; empty: the composed world.index. Added later: see ADDED_FIELDS.
    world_indices: list[int] = field(default_factory=list)


@dataclass
class TunerSpec:
    name: str = "fixed"  # preset name, recorded in results
    kind: str = "fixed"  # fixed | oracle | static | classifier | regressor | dqn | chooser
    arch: str = "mlp"  # linear | mlp | cnn (supervised and dqn trunks)
    space: str = "2d"  # 2d | 7d | library (dqn: library members)
    init: str = "scratch"  # scratch | warm (dqn)
    model: str = ""  # path of a trained model; empty: latest of this name under runs/
    best_values: str = ""  # path of best_values.json (oracle) or static_best.json (static)
    observation: str = "egocircle"  # egocircle | scan
    params: dict[str, Any] = field(default_factory=dict)  # fixed tuner: overrides of DV
    hidden: list[int] = field(default_factory=lambda: [256, 128])  # mlp / cnn trunk widths
    supervised: SupervisedSpec = field(default_factory=SupervisedSpec)
    dqn: DQNSpec = field(default_factory=DQNSpec)
    # space library: the library.json a dqn tuner's actions are the members of (its
    # trained model keeps a copy). Added later: see ADDED_FIELDS.
    library: str = ""

    def __post_init__(self) -> None:
        # `EpisodeSpec.from_dict` hands nested sections over as plain dicts.
        if isinstance(self.supervised, dict):
            self.supervised = SupervisedSpec(**self.supervised)
        if isinstance(self.dqn, dict):
            self.dqn = DQNSpec(**self.dqn)


@dataclass
class EpisodeSettings:
    timeout: float = 300.0  # sim time limit [s]
    tuner_period: float = 2.0  # tuner call period [s]; first call at one period
    no_progress_timeout: float = 0.0  # [s] end as `stuck` without progress; 0 disables
    record_trace: bool = True  # keep the driven path and the parameter trace
    # > 0: the run's clock starts once the robot is this far from its start (BARN's
    # rule, 0.1 m), and `timeout` counts from then; 0: from the episode's start. Added
    # later: see ADDED_FIELDS.
    clock_start_distance: float = 0.0


@dataclass
class EpisodeSpec:
    """Everything that determines one episode; same spec => same result."""

    world: WorldSpec = field(default_factory=WorldSpec)
    obstacles: ObstacleSpec = field(default_factory=ObstacleSpec)
    robot: RobotSpec = field(default_factory=RobotSpec)
    sensor: SensorSpec = field(default_factory=SensorSpec)
    planner: PlannerSpec = field(default_factory=PlannerSpec)
    tuner: TunerSpec = field(default_factory=TunerSpec)
    episode: EpisodeSettings = field(default_factory=EpisodeSettings)
    seed: int = 0

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> EpisodeSpec:
        parts = {}
        for name, value in data.items():
            if name == "seed":
                parts[name] = int(value)
            else:
                parts[name] = _SECTION_TYPES[name](**value)
        return cls(**parts)

    def key(self) -> str:
        """Stable hash of the spec: the episode's identity in a ledger. Fields added to
        the schema later are left out while they hold their "absent" value
        (`ADDED_FIELDS`), so adding one re-keys no existing ledger."""
        blob = json.dumps(
            without_added_defaults(self.to_dict()),
            sort_keys=True,
            separators=(",", ":"),
            default=str,
        )
        return hashlib.sha256(blob.encode()).hexdigest()[:32]


# Fields added to the schema after ledgers, sweeps and trainings were already keyed by a
# hash of the whole spec or config: (section path, field, the value that means "absent",
# i.e. the behaviour from before the field existed). Every identity hash
# (`EpisodeSpec.key`, a sweep's config hash, a DQN training's config hash) leaves such a
# field out while it holds that value, so adding a field changes no existing key and an
# old ledger still resumes; set to anything else, the field enters the hash, and the
# episode (or sweep) is a new one, as it should be. Add a row with every new field whose
# default keeps the old behaviour; never remove a row (that re-keys every ledger).
ADDED_FIELDS: tuple[tuple[tuple[str, ...], str, Any], ...] = (
    (("tuner", "supervised"), "patience", None),
    (("tuner", "supervised"), "min_delta", 0.0),
    (("tuner", "dqn"), "train_seed", None),
    (("tuner", "dqn"), "world_indices", []),
    (("tuner",), "library", ""),
    (("world",), "index", 0),
    (("world",), "start_jitter", 0.0),
    (("world",), "yaw_jitter", 0.0),
    (("episode",), "clock_start_distance", 0.0),
)


def without_added_defaults(data: dict) -> dict:
    """A copy of a spec's (or a composed config's) plain dict without the `ADDED_FIELDS`
    that hold their "absent" value; the input is left as it is."""
    # Copies only the sections on the way to a dropped field (a key is made for every
    # episode of a sweep's plan; a deep copy of the whole spec was a quarter of it).
    out = dict(data)
    for path, name, absent in ADDED_FIELDS:
        section = out
        for part in path:
            child = section.get(part)
            if not isinstance(child, dict):
                section = None
                break
            section[part] = section = dict(child)
        if section is None or name not in section:
            continue
        value = section[name]
        # 0 and 0.0 are one value; False is not (to Python `False == 0.0`)
        same = (
            value is None if absent is None else (not isinstance(value, bool) and value == absent)
        )
        if same:
            del section[name]
    return out


_SECTION_TYPES = {
    "world": WorldSpec,
    "obstacles": ObstacleSpec,
    "robot": RobotSpec,
    "sensor": SensorSpec,
    "planner": PlannerSpec,
    "tuner": TunerSpec,
    "episode": EpisodeSettings,
}
