"""Benchmark suites as data: which policies, on which scenarios, crowds, visibilities and cases.

A suite is a TOML file (the shipped ones live beside this module: `paper`, `realcrowd`, `quick`):

    name = "paper"
    preset = "paper"                 # simulator preset of every cell
    phase = "test"                   # seeds: case k of phase p uses seed offset(p) + k (CrowdNav)
    cases = 500                      # cases first_case .. first_case + cases - 1
    first_case = 0
    policies = "available"           # or a list of names and tables; "available" = ORCA, RVO + every shipped
                                     # checkpoint; a table sets one policy's own keys (below)
    scenarios = ["circle_crossing"]  # replay scenarios need `recordings`
    recordings = []                  # shipped names or obsmat.txt paths (replay only)
    humans = [5, 10, 15, 20]         # ignored by replay cells: a recording brings its own pedestrians
    visible = [false, true]
    human_policies = []              # crowds' human models (orca, social_force, linear); [] = the preset's

    [render]                         # side-by-side trajectories of chosen cases for all policies
    cases = [0, 7]
    humans = 5
    visible = false
    gif = true
    failures = 0                     # also draw each policy's first N failed cases per cell (at `humans`)

The cells of a suite are the product policies x scenarios (x recordings) x humans x visible
(x human_policies, when given; replay cells keep their recorded pedestrians).

A policy may be a table instead of a name, to benchmark a user's checkpoint or class, or one
policy several ways (`name` labels its rows and must be unique; every other key is optional):

    policies = ["orca", "aemcarl",
                {name = "aemcarl_cv", policy = "aemcarl", lookahead = "constant_velocity"},
                {name = "mine", policy = "sarl", checkpoint = "runs/sarl/best.pt"},
                {name = "sf_crowd", policy = "sarl", human_policy = "social_force", kinematics = "holonomic"},
                {name = "plugin", policy = "my_pkg.policies:Mine"}]
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from aemcarl.errors import ConfigError, unknown_name
from aemcarl.sim.config import PRESETS, SCENARIOS, SimConfig, make_config
from aemcarl.sim.scenarios import case_seed

SHIPPED_SUITES = ("paper", "realcrowd", "quick", "deployable", "deployable_robust", "deployable_all", "robust",
                  "robust_mix", "seeds", "reproduction", "obstacles")
_KIND_NAMES = {int: "an integer (or a list of them)", bool: "true or false (or a list)", str: "a string (or a list)"}


@dataclass(frozen=True)
class RenderSpec:
    """Which episodes to draw side by side for every policy."""

    cases: tuple[int, ...] = ()
    humans: int = 5
    visible: bool = False
    scenario: str | None = None
    """Default: the suite's first scenario."""
    recording: str | None = None
    gif: bool = True
    failures: int = 0
    """Also draw the first `failures` failed episodes of each policy in every cell at `humans` people
    and every replay cell, one figure per cell (`failures/`): what a failure looks like, not only its rate."""


LOOKAHEADS = ("ground_truth", "constant_velocity", "learned")


@dataclass(frozen=True)
class PolicyEntry:
    """One policy of a suite: what plays (`policy`, its `checkpoint`, `lookahead`) and in which simulation."""

    name: str
    """Label of its rows (default: `policy`)."""
    policy: str
    """A registry name or a user's `module:Class`."""
    checkpoint: str | None = None
    """Weights file (default: the shipped checkpoint of `policy`)."""
    lookahead: str | None = None
    """ground_truth, constant_velocity or learned (default: as trained)."""
    human_policy: str | None = None
    """The crowd's human model in this policy's cells (default: the preset's)."""
    kinematics: str | None = None
    """The robot's kinematics in this policy's cells (default: the preset's)."""

    @classmethod
    def from_value(cls, value: object, where: str) -> PolicyEntry:
        """A suite's `policies` item: a name, or a table with `policy` and optional keys."""
        if isinstance(value, str):
            return cls(name=value, policy=value)
        if not isinstance(value, dict):
            raise ConfigError(f"{where}: a policy must be a name or a table, got {value!r}")
        keys = {f.name for f in dataclasses.fields(cls)}
        for key in value:
            if key not in keys:
                raise unknown_name("policy key", key, keys, where=where)
        if not isinstance(value.get("policy"), str):
            raise ConfigError(f"{where}: a policy table needs policy = \"NAME\", got {value!r}")
        for key, item in value.items():
            if not isinstance(item, str):
                raise ConfigError(f"{where}: policy key {key} must be a string, got {item!r}")
        entry = cls(**{"name": value["policy"], **value})
        if entry.lookahead is not None and entry.lookahead not in LOOKAHEADS:
            raise unknown_name("lookahead", entry.lookahead, LOOKAHEADS, where=where)
        if entry.checkpoint is not None and not Path(entry.checkpoint).is_file():
            raise ConfigError(f"{where}: policy {entry.name!r}: no checkpoint at {entry.checkpoint!r}")
        return entry

    def to_value(self) -> str | dict:
        """The TOML/JSON form: the bare name when nothing else is set."""
        data = {k: v for k, v in dataclasses.asdict(self).items() if v is not None}
        return self.name if data == {"name": self.name, "policy": self.name} else data


@dataclass(frozen=True)
class Cell:
    """One policy in one setting: the unit of a summary row."""

    entry: PolicyEntry
    scenario: str
    recording: str | None
    humans: int | None  # None: the recording's own pedestrians
    visible: bool
    human_policy: str | None = None
    """The crowd's human model (None: the preset's, or the policy entry's own)."""

    @property
    def policy(self) -> str:
        """The policy's label (its rows' name)."""
        return self.entry.name

    @property
    def key(self) -> str:
        """Stable text key (episodes.jsonl, summary rows, comparisons)."""
        where = f"{self.scenario}:{self.recording}" if self.recording else self.scenario
        crowd = "recorded" if self.humans is None else str(self.humans)
        key = f"{self.policy}|{where}|{crowd}|{'visible' if self.visible else 'invisible'}"
        return key if self.human_policy is None else f"{key}|{self.human_policy}"

    def sim_config(self, preset: str) -> SimConfig:
        """The simulator config of this cell."""
        overrides: dict = {"scenario": self.scenario, "train_scenario": self.scenario,
                           "robot_visible": self.visible}
        if self.humans is not None:
            overrides["human_num"] = self.humans
        if self.recording is not None:
            overrides["recording"] = self.recording
        if self.human_policy is not None:
            overrides["human_policy"] = self.human_policy
        for key in ("human_policy", "kinematics"):  # a policy's own setting wins
            if getattr(self.entry, key) is not None:
                overrides[key] = getattr(self.entry, key)
        return make_config(preset, **overrides)


@dataclass(frozen=True)
class Suite:
    """A whole benchmark: its cells and cases."""

    name: str
    policies: tuple[PolicyEntry, ...] | str = "available"
    preset: str = "paper"
    phase: str = "test"
    cases: int = 500
    first_case: int = 0
    scenarios: tuple[str, ...] = ("circle_crossing",)
    recordings: tuple[str, ...] = ()
    humans: tuple[int, ...] = (5,)
    visible: tuple[bool, ...] = (False,)
    human_policies: tuple[str, ...] = ()
    description: str = ""
    render: RenderSpec = field(default_factory=RenderSpec)

    def __post_init__(self) -> None:
        where = f"suite {self.name!r}"
        for key, kind, values in (("cases", int, [self.cases]), ("first_case", int, [self.first_case]),
                                  ("humans", int, self.humans), ("visible", bool, self.visible),
                                  ("scenarios", str, self.scenarios), ("recordings", str, self.recordings),
                                  ("human_policies", str, self.human_policies),
                                  ("phase", str, [self.phase]), ("preset", str, [self.preset])):
            for value in values:
                if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
                    raise ConfigError(f"{where}: {key} must be {_KIND_NAMES[kind]}, got {value!r}")
        if self.preset not in PRESETS:
            raise unknown_name("preset", self.preset, PRESETS, where=f"suite {self.name!r}")
        for scenario in self.scenarios:
            if scenario not in SCENARIOS:
                raise unknown_name("scenario", scenario, SCENARIOS, where=f"suite {self.name!r}")
        if "replay" in self.scenarios and not self.recordings:
            raise ConfigError(f"suite {self.name!r}: scenario 'replay' needs recordings = [...]")
        if self.cases < 1:
            raise ConfigError(f"suite {self.name!r}: cases must be >= 1, got {self.cases!r}")
        case_seed(self.phase, self.first_case)  # phase known and both ends in range, or a one-line error
        case_seed(self.phase, self.first_case + self.cases - 1)
        if any(h < 0 for h in self.humans):
            raise ConfigError(f"suite {self.name!r}: humans must be >= 0, got {list(self.humans)!r}")
        from aemcarl.policies.loading import base_policy, plugin_factory
        from aemcarl.policies.registry import POLICY_NAMES

        labels = [entry.name for entry in self.policy_entries()]
        for label in {label for label in labels if labels.count(label) > 1}:
            raise ConfigError(f"suite {self.name!r}: policy name {label!r} appears twice (give each a name = ...)")
        for entry in self.policy_entries():
            if base_policy(entry.policy) not in POLICY_NAMES and plugin_factory(entry.policy) is None:
                raise unknown_name("policy", entry.policy, POLICY_NAMES, where=f"suite {self.name!r}")
            for model in self.human_policies or (None,):  # a bad human model or kinematics fails here, in one line
                Cell(entry, self.scenarios[0], self.recordings[0] if self.recordings else None, None, False,
                     model).sim_config(self.preset)

    def policy_entries(self) -> tuple[PolicyEntry, ...]:
        """The suite's policies; "available" means ORCA, RVO and every policy with a shipped checkpoint."""
        if self.policies == "available":
            return tuple(PolicyEntry(name, name) for name in available_policies())
        return tuple(self.policies)

    def policy_names(self) -> tuple[str, ...]:
        """The labels of the suite's policies, in order."""
        return tuple(entry.name for entry in self.policy_entries())

    def entry(self, label: str) -> PolicyEntry:
        """The policy labelled `label`."""
        return {entry.name: entry for entry in self.policy_entries()}[label]

    def case_numbers(self) -> list[int]:
        """The case numbers every cell plays."""
        return list(range(self.first_case, self.first_case + self.cases))

    def cells(self) -> list[Cell]:
        """Every (policy, scenario, recording, humans, visible) of the suite, in a stable order."""
        settings = []
        crowds = self.human_policies or (None,)
        for scenario in self.scenarios:
            if scenario == "replay":
                settings += [(scenario, rec, None, None) for rec in self.recordings]
            else:
                settings += [(scenario, None, h, model) for model in crowds for h in self.humans]
        return [Cell(entry, scenario, rec, humans, visible, model)
                for entry, (scenario, rec, humans, model), visible
                in itertools.product(self.policy_entries(), settings, self.visible)]

    def to_dict(self) -> dict:
        """Plain dict (JSON-ready): the suite as written, and `resolved_policies`."""
        data = dataclasses.asdict(self)
        data["policies"] = self.policies if isinstance(self.policies, str) else [p.to_value() for p in self.policies]
        data["resolved_policies"] = list(self.policy_names())
        return data


def suite_settings(suite: Suite | dict) -> dict:
    """What must match for a results folder to be resumed: the suite as written (JSON form).

    Its description and what it draws are left out: they change no episode.

    With `policies = "available"` a newly shipped checkpoint adds its cells to an old folder.
    """
    data = suite.to_dict() if isinstance(suite, Suite) else dict(suite)
    for key in ("resolved_policies", "description", "render"):
        data.pop(key, None)
    return json.loads(json.dumps(data))


def changed_policies(saved: dict, suite: Suite) -> tuple[list[str], list[str]] | None:
    """(added, dropped) policy names of `suite` against a results folder of `saved` settings; None if it cannot go on.

    A folder goes on when the suite is the same but for policies added or dropped, the kept ones in their
    order: an episode is keyed by its policy's name, so the kept policies' episodes stay valid, the added
    ones' cells are played, and the dropped ones' episodes stay in the file, out of the tables. A name
    dropped and added again with other settings (another lookahead, say) cannot go on.
    """
    old, new = suite_settings(saved), suite_settings(suite)
    if isinstance(old.get("policies"), str) or isinstance(new.get("policies"), str):
        return None
    before, after = old.pop("policies", []), new.pop("policies", [])
    if old != new or [value for value in before if value in after] != [value for value in after if value in before]:
        return None

    def names(values: list) -> list[str]:
        return [PolicyEntry.from_value(value, "policies").name for value in values]

    added, dropped = names([v for v in after if v not in before]), names([v for v in before if v not in after])
    return None if set(added) & set(dropped) else (added, dropped)


def available_policies() -> tuple[str, ...]:
    """ORCA, RVO and every learned policy whose checkpoint ships with the package, in registry order."""
    from aemcarl.policies.loading import shipped_checkpoint
    from aemcarl.policies.registry import LEARNED

    return ("orca", "rvo", *(name for name in LEARNED if shipped_checkpoint(name).is_file()))


def suite_path(name_or_path: str) -> Path:
    """Path of a shipped suite name or of a user's TOML file."""
    if name_or_path in SHIPPED_SUITES:
        return Path(str(resources.files("aemcarl.benchmark") / "suites" / f"{name_or_path}.toml"))
    path = Path(name_or_path)
    if path.suffix != ".toml" or not path.is_file():
        raise ConfigError(
            f"suite {name_or_path!r} not found: give a shipped suite ({', '.join(SHIPPED_SUITES)}) or a .toml file"
        )
    return path


def load_suite(name_or_path: str) -> Suite:
    """Read and check a suite; unknown keys and bad values are one-line ConfigErrors."""
    path = suite_path(name_or_path)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from exc
    return suite_from_dict(data, default_name=path.stem)


def suite_from_dict(data: dict, default_name: str = "suite") -> Suite:
    """A `Suite` from its TOML/JSON form."""
    data = dict(data)
    data.setdefault("name", default_name)
    allowed = {f.name for f in dataclasses.fields(Suite)}
    for key in data:
        if key not in allowed:
            raise unknown_name("key", key, allowed, where=f"suite {data['name']!r}")
    render = dict(data.pop("render", {}))
    render_keys = {f.name for f in dataclasses.fields(RenderSpec)}
    for key in render:
        if key not in render_keys:
            raise unknown_name("key in [render]", key, render_keys, where=f"suite {data['name']!r}")
    if "cases" in render:
        render["cases"] = tuple(render["cases"])
    failures = render.get("failures", 0)
    if isinstance(failures, bool) or not isinstance(failures, int) or failures < 0:  # TOML's true is no count
        raise ConfigError(f"suite {data['name']!r}: [render] failures must be a whole number >= 0, "
                          f"got {render['failures']!r}")
    for key in ("scenarios", "recordings", "humans", "visible", "human_policies"):
        if key in data:
            value = data[key]
            data[key] = tuple(value) if isinstance(value, list) else (value,)
    if isinstance(data.get("policies"), list | tuple):
        data["policies"] = tuple(PolicyEntry.from_value(p, f"suite {data['name']!r}") for p in data["policies"])
    elif data.get("policies", "available") != "available":
        raise ConfigError(f"suite {data['name']!r}: policies must be a list of names or \"available\"")
    try:
        return Suite(**data, render=RenderSpec(**render))
    except TypeError as exc:  # wrong value types
        raise ConfigError(f"suite {data['name']!r}: {exc}") from exc
