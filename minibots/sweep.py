"""Sweep files: a grid of configs (cells), each resolved and checked before anything runs.

A sweep file names a ``base`` config and the cells: a ``grid`` of dotted keys (cartesian
product) and/or an explicit list of ``cells``, plus optional ``set`` overrides for every
cell and named ``profiles`` (budgets). ``minibots.sweep_runs`` trains them.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .config import Config, ConfigError, from_dict, read_yaml, set_keys
from .errors import MinibotsError

SWEEP_KEYS = ("base", "set", "grid", "cells", "profiles")
SWEEP_FILE = "sweep.yaml"   # written first into DIR, under SWEEP_HEADER: marks a sweep directory
# The two comment lines minibots writes above the sweep file's text in DIR/sweep.yaml.
SWEEP_HEADER = re.compile(r"# profile: .*\n# --set: \[.*\]\n")
PROFILE_KEYS = ("set", "when")


@dataclass
class Cell:
    """One grid point: its id, the dotted keys it sets, and its resolved config."""

    id: str
    keys: dict[str, Any]
    config: Config


@dataclass
class Sweep:
    """A parsed sweep file with its cells resolved under one profile."""

    path: Path
    text: str
    profile: str | None
    swept: list[str]
    overrides: list[str] = field(default_factory=list)   # --set, for every cell
    cells: list[Cell] = field(default_factory=list)


def sweep_header(sweep: Sweep) -> str:
    """The lines above the sweep file's text in DIR/sweep.yaml: its profile and --set."""
    return f"# profile: {sweep.profile}\n# --set: {sweep.overrides}\n"


def is_sweep_dir(path: Path) -> bool:
    """Whether minibots' sweep wrote DIR: a sweep.yaml that starts with SWEEP_HEADER (a
    sweep file copied there by hand does not)."""
    try:
        with open(Path(path) / SWEEP_FILE, encoding="utf-8", errors="replace") as fh:
            head = fh.readline() + fh.readline()
    except OSError:
        return False
    return SWEEP_HEADER.fullmatch(head) is not None


# ---------------------------------------------------------------- the sweep file

def _mapping(value: Any, where: str) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
        raise ConfigError(f"{where} = {value!r}: expected a mapping of dotted config keys")
    return value


def _profile_keys(profiles: dict, profile: str | None, path: Path) -> tuple[str | None, dict,
                                                                             list[dict]]:
    """The chosen profile's overrides and conditional rules (quick by default)."""
    if not profiles:
        if profile is not None:
            raise ConfigError(f"--profile {profile}: {path} defines no profiles")
        return None, {}, []
    if profile is None:
        profile = "quick" if "quick" in profiles else next(iter(profiles))
    if profile not in profiles:
        raise ConfigError(f"--profile {profile}: {path} defines {', '.join(profiles)}")
    spec = _mapping(profiles[profile], f"profiles.{profile}")
    unknown = set(spec) - set(PROFILE_KEYS)
    if unknown:
        raise ConfigError(f"profiles.{profile}.{sorted(unknown)[0]}: unknown key (expected "
                          f"{', '.join(PROFILE_KEYS)})")
    rules = spec.get("when") or []
    if not isinstance(rules, list):
        raise ConfigError(f"profiles.{profile}.when = {rules!r}: expected a list of "
                          f"{{match: {{...}}, set: {{...}}}}")
    for n, rule in enumerate(rules):
        if not isinstance(rule, dict) or set(rule) != {"match", "set"}:
            raise ConfigError(f"profiles.{profile}.when[{n}] = {rule!r}: expected "
                              f"{{match: {{KEY: VALUE}}, set: {{KEY: VALUE}}}}")
        _mapping(rule["match"], f"profiles.{profile}.when[{n}].match")
        _mapping(rule["set"], f"profiles.{profile}.when[{n}].set")
    return profile, _mapping(spec.get("set"), f"profiles.{profile}.set"), rules


def _grid_points(data: dict) -> list[dict]:
    """Cartesian product of ``grid`` times the explicit ``cells`` list."""
    grid = _mapping(data.get("grid"), "grid")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ConfigError(f"grid.{key} = {values!r}: expected a non-empty list of values")
    cells = data.get("cells")
    if cells is None:
        cells = [{}]
    if not isinstance(cells, list) or not cells:
        raise ConfigError(f"cells = {cells!r}: expected a non-empty list of mappings")
    explicit = [_mapping(c, f"cells[{n}]") for n, c in enumerate(cells)]
    if not grid and explicit == [{}]:
        raise ConfigError("the sweep defines no cells: add a grid or a cells list")
    product = [dict(zip(grid, values)) for values in itertools.product(*grid.values())]
    return [{**c, **g} for c in explicit for g in product]


def cell_id(keys: dict[str, Any]) -> str:
    """A readable, filesystem-safe id naming a cell's swept values."""
    parts = [f"{key}={_text(value)}" for key, value in keys.items()]
    slug = re.sub(r"[^A-Za-z0-9._=,+-]", "_", ",".join(parts)) or "base"
    if len(slug) > 120:
        slug = slug[:100] + "-" + hashlib.sha256(slug.encode()).hexdigest()[:12]
    return slug


def _text(value: Any) -> str:
    if isinstance(value, (dict, list)):
        return hashlib.sha256(json.dumps(value, sort_keys=True).encode()).hexdigest()[:8]
    return str(value).lower() if isinstance(value, bool) else str(value)


def _matches(config_data: dict, match: dict) -> bool:
    """Whether a cell's resolved config has every value a ``when`` rule asks for."""
    for key, want in match.items():
        node: Any = config_data
        for part in key.split("."):
            node = node.get(part) if isinstance(node, dict) else None
        if isinstance(node, dict) and "name" in node:   # a scenario matched by name
            node = node["name"]
        if node != want:
            return False
    return True


def load_sweep(path: str | Path, profile: str | None = None,
               overrides: list[str] | None = None) -> Sweep:
    """Parse and validate a sweep file and resolve every cell's config, checked (a bad
    cell fails the whole sweep before anything runs).

    Precedence: base, the file's ``set``, the profile, ``overrides`` (``--set``), the
    cell's own keys, and last the profile's ``when`` rules for matching cells (which the
    cell's keys still win over).
    """
    from .config import parse_override, to_dict
    from .world import build_world

    path = Path(path)
    data = read_yaml(path)
    unknown = set(data) - set(SWEEP_KEYS)
    if unknown:
        raise ConfigError(f"{path}: unknown key {sorted(unknown)[0]!r} (expected "
                          f"{', '.join(SWEEP_KEYS)})")
    if "base" not in data or not isinstance(data["base"], str):
        raise ConfigError(f"{path}: base = {data.get('base')!r}: expected the path of a "
                          f"config file, relative to the sweep file")
    base_path = (path.parent / data["base"]).resolve()
    base = read_yaml(base_path)
    common = _mapping(data.get("set"), "set")
    profile, profile_set, rules = _profile_keys(_mapping(data.get("profiles"), "profiles"),
                                                profile, path)
    command_line = [parse_override(text) for text in overrides or []]
    points = _grid_points(data)
    swept = list(dict.fromkeys(k for p in points for k in p))
    sweep = Sweep(path=path, text=path.read_text(), profile=profile, swept=swept,
                  overrides=list(overrides or []))
    ids = set()
    for point in points:
        id_ = cell_id(point)
        if id_ in ids:
            raise ConfigError(f"{path}: two cells set the same values {point}")
        ids.add(id_)
        try:
            resolved = set_keys(base, common.items(), "set")
            resolved = set_keys(resolved, profile_set.items(), "profile")
            resolved = set_keys(set_keys(resolved, command_line), point.items(), "cell")
            extra = {}
            for rule in rules:
                if _matches(to_dict(from_dict(resolved)), rule["match"]):
                    extra.update(rule["set"])
            config = from_dict(set_keys(set_keys(resolved, extra.items(), "profile"),
                                        point.items(), "cell"))
            build_world(config.scenario)
        except MinibotsError as exc:
            raise ConfigError(f"{path}: cell {id_}: {exc}") from None
        sweep.cells.append(Cell(id=id_, keys=point, config=config))
    return sweep


def describe(sweep: Sweep) -> str:
    """One line per cell: id and swept values (for --dry-run)."""
    lines = [f"{len(sweep.cells)} cells, profile {sweep.profile or '-'}"]
    for cell in sweep.cells:
        lines.append(f"  {cell.id}  ({cell.config.train.runs} runs x "
                     f"{cell.config.train.episodes:,} episodes)")
    return "\n".join(lines)

