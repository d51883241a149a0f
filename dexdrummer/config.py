"""Hydra config composition for the jobs the CLI runs.

The configs live in ``conf/`` at the repository root and ship inside the wheel
(``dexdrummer.paths`` finds them; ``DEXDRUMMER_CONF`` overrides where). Jobs
compose them with overrides from the command line; a bad override or an
impossible value is a ``ConfigError``: one line, exit 2.
"""

from __future__ import annotations

import collections.abc
import dataclasses
import types
import typing
from pathlib import Path
from typing import Any, Mapping, Sequence

from dexdrummer.errors import DexDrummerError
from dexdrummer.paths import conf_dir


class ConfigError(DexDrummerError):
    """An override or config value that cannot be used."""


def config_dir() -> Path:
    path = conf_dir()
    if not (path / "config.yaml").is_file():
        raise ConfigError(f"{path}: no config.yaml here (set DEXDRUMMER_CONF to the conf/ folder)")
    return path


def group_options(group: str) -> list[str]:
    """The options of a config group (``conf/GROUP/*.yaml``); empty if ``group`` is not one."""
    path = config_dir() / group
    return sorted(p.stem for p in path.glob("*.yaml")) if path.is_dir() else []


def config_groups() -> list[str]:
    """The groups the root config composes (its defaults list: task, planner, ..., preset). Other
    folders of ``conf/`` (``mappings/``, ``kit/``, ``grasps/``) hold files that keys name, not groups."""
    import yaml

    defaults = yaml.safe_load((config_dir() / "config.yaml").read_text()).get("defaults") or []
    groups = []
    for entry in defaults:
        if isinstance(entry, dict):
            groups += [str(k).removeprefix("optional ").removeprefix("override ").strip() for k in entry]
    return groups


def check_group_choices(overrides: Sequence[str]) -> None:
    """Every ``GROUP=OPTION`` names an option that exists. Hydra checks this itself except for an
    optional group (``optional preset``), where a misspelt option silently composes nothing."""
    groups = config_groups()
    for o in overrides:
        key, sep, value = o.partition("=")
        group = key.lstrip("+~")
        options = group_options(group) if sep and group in groups else []
        if options and value not in ("null", "") and value not in options:
            raise ConfigError(f"no {group} {value!r} (options: {', '.join(options)})")


# Keys that hold a list, which a command line writes comma-separated (``video.cameras=drummer,front``):
# hydra reads a bare comma-separated value as a sweep and refuses it outside one.
LIST_KEYS = ("video.cameras",)


# Other spellings of a root key: ``song`` is the song's name, so what repeats it sits beside it
# (``repeat=N``), and ``song.repeat=N``, which a user may type for it, means the same.
KEY_ALIASES = {"song.repeat": "repeat"}


def aliased(override: str) -> str:
    """``ALIAS=v`` as ``KEY=v`` for the ``KEY_ALIASES``; any other override as it is."""
    key, sep, value = override.partition("=")
    return f"{KEY_ALIASES[key]}={value}" if sep and key in KEY_ALIASES else override


def bracket_lists(override: str) -> str:
    """``KEY=a,b`` as ``KEY=[a,b]`` for the ``LIST_KEYS``; any other override as it is."""
    key, sep, value = override.partition("=")
    if sep and key.lstrip("+") in LIST_KEYS and "," in value and not value.lstrip().startswith("["):
        return f"{key}=[{value}]"
    return override


def split_own(overrides: Sequence[str], keys: Sequence[str]) -> tuple[dict[str, str], list[str]]:
    """A command's own ``key=value`` options (those in ``keys``), and the rest for hydra."""
    own, rest = {}, []
    for o in overrides:
        key, sep, value = o.partition("=")
        if not sep:
            raise ConfigError(f"expected KEY=VALUE, got {o!r}")
        (own.__setitem__(key, value) if key in keys else rest.append(o))
    return own, rest


def dotlist(overrides: Sequence[str]):
    """``key=value`` overrides as an OmegaConf config, a grammar error as one line."""
    from omegaconf import OmegaConf

    try:
        return OmegaConf.from_dotlist(list(overrides))
    except Exception as exc:  # omegaconf's grammar errors
        raise ConfigError(f"bad override: {str(exc).splitlines()[0]}") from None


def compose(overrides: Sequence[str] = (), config_name: str = "config"):
    """The composed config (an OmegaConf ``DictConfig``) for ``overrides``."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    check_group_choices(overrides)
    try:
        with initialize_config_dir(str(config_dir()), version_base="1.3", job_name="dexdrummer"):
            return hydra_compose(config_name, overrides=[bracket_lists(aliased(o)) for o in overrides])
    except (HydraException, OmegaConfBaseException) as exc:
        raise composition_error(exc, key_hint=" (`dexdrummer config` prints every key)") from None


def composition_error(exc: Exception, prefix: str = "", key_hint: str = "") -> ConfigError:
    """Hydra's failure to compose a config as one line: an unknown key named (with ``key_hint``),
    anything else by its first line; ``prefix`` says whose config it was (default "bad config: ")."""
    from hydra.errors import ConfigCompositionException
    from omegaconf.errors import ConfigAttributeError, ConfigKeyError

    first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    # A key under no known node is a ConfigKeyError; one under a known node (video.bogus) an attribute error.
    if isinstance(exc, ConfigCompositionException) and isinstance(exc.__cause__, (ConfigKeyError, ConfigAttributeError)):
        key = first.split("'")[1] if first.count("'") >= 2 else first
        return ConfigError(f"{prefix}unknown key {key!r}{key_hint}")
    return ConfigError(f"{prefix or 'bad config: '}{first}")


def unknown_keys(base, overrides) -> list[str]:
    """The dotted keys set in ``overrides`` (an OmegaConf config) that ``base`` does not have."""
    from omegaconf import DictConfig

    missing = []

    def walk(node, ref, prefix):
        for key in node.keys():
            name = f"{prefix}{key}"
            if not isinstance(ref, DictConfig) or key not in ref:
                missing.extend(_leaves(node[key], name))
            elif isinstance(node[key], DictConfig) and isinstance(ref[key], DictConfig):
                walk(node[key], ref[key], name + ".")

    walk(overrides, base, "")
    return missing


def _leaves(node, name: str) -> list[str]:
    from omegaconf import DictConfig

    if isinstance(node, DictConfig) and len(node):
        return [leaf for key in node.keys() for leaf in _leaves(node[key], f"{name}.{key}")]
    return [name]


def typed(cls, data: Mapping[str, Any], where: str):
    """``cls(**data)`` for a config dataclass, each value first checked against its field's type:
    an unknown key or a value of the wrong kind is a ``ConfigError`` that names the key
    (``where.key``), rather than a comparison failing somewhere inside with no key named."""
    hints = typing.get_type_hints(cls)
    unknown = sorted(set(data) - {f.name for f in dataclasses.fields(cls)})
    if unknown:
        raise ConfigError(f"{where}: unknown keys {unknown}")
    values = {k: coerce(v, hints[k], f"{where}.{k}") for k, v in data.items()}
    try:
        return cls(**values)
    except TypeError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def coerce(value, tp, key: str):
    """``value`` as type ``tp`` (a field annotation: float, int, bool, str, ``X | None``, tuples,
    mappings, config dataclasses), or a ``ConfigError`` naming ``key``."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        if len(inner) == 1:
            return coerce(value, inner[0], key)
        return value
    if tp is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        raise ConfigError(f"{key} must be a number, not {value!r}")
    if tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
        raise ConfigError(f"{key} must be a whole number, not {value!r}")
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{key} must be true or false, not {value!r}")
    if tp is str:
        if isinstance(value, (str, int, float)) and not isinstance(value, bool):
            return str(value)
        raise ConfigError(f"{key} must be a string, not {value!r}")
    if origin is tuple and len(args) == 2 and args[1] is Ellipsis:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{key} must be a list, not {value!r}")
        return tuple(coerce(v, args[0], f"{key}[{i}]") for i, v in enumerate(value))
    if origin in (collections.abc.Mapping, dict):
        if not isinstance(value, collections.abc.Mapping):
            raise ConfigError(f"{key} must be a mapping, not {value!r}")
        return {k: coerce(v, args[1], f"{key}.{k}") for k, v in value.items()} if args else dict(value)
    if dataclasses.is_dataclass(tp) and isinstance(value, collections.abc.Mapping):
        return typed(tp, value, key)
    return value


def to_yaml(cfg) -> str:
    from omegaconf import OmegaConf

    return OmegaConf.to_yaml(cfg, resolve=True)
