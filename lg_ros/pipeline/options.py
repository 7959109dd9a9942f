"""The settings of one `lg pipeline` run: config/pipeline.yaml, then command-line overrides."""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from lg_ros.errors import ConfigError
from lg_ros.pipeline.processes import STOP_TIMEOUT

_FILE_ONLY = {'quick'}                      # keys of the file that are not options


@dataclass(frozen=True)
class RestartPolicy:
    """How the supervisor restarts a node that died: at most `max_restarts` in any
    `window` seconds, each after a delay that doubles from `backoff` up to `backoff_max`."""

    max_restarts: int = 5
    window: float = 300.0
    backoff: float = 0.5
    backoff_max: float = 8.0

    @classmethod
    def from_dict(cls, doc: dict, where: str) -> 'RestartPolicy':
        unknown = sorted(map(str, set(doc) - set(cls.__dataclass_fields__)))
        if unknown:
            raise ConfigError(f'{where}: unknown restart key {unknown[0]!r} '
                              f'(known: {", ".join(cls.__dataclass_fields__)})')
        values = {}
        for key, value in doc.items():
            kinds = (int,) if key == 'max_restarts' else (int, float)
            if isinstance(value, bool) or not isinstance(value, kinds) or value != value:
                raise ConfigError(f'{where}: restart {key} must be a number, got {value!r}')
            values[key] = value
        policy = cls(**values)
        if not (0 <= policy.max_restarts and 0 < policy.window < math.inf
                and 0 <= policy.backoff <= policy.backoff_max < math.inf):
            raise ConfigError(f'{where}: restart needs max_restarts >= 0, 0 < window and '
                              f'0 <= backoff <= backoff_max, all finite; got {values}')
        return policy


@dataclass(frozen=True)
class PipelineOptions:
    run_name: str = ''
    bags_dir: Path = Path('bags')
    resume_from: str = ''                     # a stopped run whose optimiser state to resume
    simulators: int = 1
    gear_config: Path | None = None
    scm_config: Path | None = None            # an SCM file; else `scm` (inline) is the goal
    scm: dict = field(default_factory=dict)
    cases: Path | None = None                 # landing cases YAML; None = the gear's own drop
    params_files: dict = field(default_factory=dict)  # node -> ROS params file
    startup_timeout: float = 300.0
    stop_timeout: float = STOP_TIMEOUT
    hang_timeout: float = 10.0                # [s] of heartbeat silence that makes a node hung
    restart: RestartPolicy = RestartPolicy()
    progress: bool = True

    @classmethod
    def from_config(cls, path: str | Path, quick: bool = False,
                    **overrides: Any) -> 'PipelineOptions':
        """Options from config/pipeline.yaml; relative paths are relative to that file.

        The SCM run is the file's `scm_config` (the paper's config/scm.yaml), or with
        `quick` its `quick` settings. An `scm_config` override (`--scm`) replaces the
        file's SCM settings; an `scm` override (inline settings) replaces them too."""
        path = Path(path)
        try:
            doc = yaml.safe_load(path.read_text()) or {}
        except yaml.YAMLError as exc:
            raise ConfigError(f'{path}: not valid YAML ({str(exc).splitlines()[0]})') from None
        if not isinstance(doc, dict):
            raise ConfigError(f'{path}: expected a mapping of pipeline settings')
        known = ({f for f in cls.__dataclass_fields__} - {'progress', 'resume_from'}) | _FILE_ONLY
        unknown = sorted(map(str, set(doc) - known))
        if unknown:
            raise ConfigError(f'{path}: unknown key {unknown[0]!r} (known: {", ".join(sorted(known))})')
        here = path.parent

        def get(key: str, kinds: tuple[type, ...], default):
            value = doc.get(key)
            if value is None or value == '':
                return default
            if isinstance(value, bool) or not isinstance(value, kinds):
                names = ' or '.join('number' if k is float else k.__name__ for k in kinds)
                raise ConfigError(f'{path}: {key} must be a {names}, got {value!r}')
            return value

        def rel(value):
            return None if value is None else (here / value).resolve()

        params_files = get('params_files', (dict,), {})
        if not all(isinstance(p, str) for p in params_files.values()):
            raise ConfigError(f'{path}: params_files must map node names to file paths')
        timeouts = {key: float(get(key, (int, float), default)) for key, default in
                    (('startup_timeout', 300.0), ('stop_timeout', STOP_TIMEOUT),
                     ('hang_timeout', 10.0))}
        for key, value in timeouts.items():
            if key != 'hang_timeout' and not 0 < value < float('inf'):
                raise ConfigError(f'{path}: {key} must be a time > 0, got {value}')
        options = cls(
            run_name=str(get('run_name', (str, int), '')),
            bags_dir=Path(get('bags_dir', (str,), 'bags')),
            simulators=get('simulators', (int,), 1),
            gear_config=rel(get('gear_config', (str,), None)),
            scm_config=None if quick else rel(get('scm_config', (str,), None)),
            scm=dict(get('quick' if quick else 'scm', (dict,), {})),
            cases=rel(get('cases', (str,), None)),
            params_files={str(node): rel(p) for node, p in params_files.items()},
            restart=RestartPolicy.from_dict(get('restart', (dict,), {}), str(path)),
            **timeouts)
        overrides = {k: v for k, v in overrides.items() if v is not None}
        for key in ('bags_dir', 'gear_config', 'scm_config', 'cases'):
            if key in overrides:
                overrides[key] = Path(overrides[key]).resolve()
        if overrides.get('scm_config') is not None and 'scm' not in overrides:
            overrides['scm'] = {}
        options = replace(options, **overrides)
        if options.simulators < 1:
            raise ConfigError(f'simulators must be >= 1, got {options.simulators}')
        _check_hang_timeout(options.hang_timeout, str(path))
        from lg_ros.scm import load_scm_config
        load_scm_config(options.scm_config, options.scm or None)  # bad SCM settings fail here
        if options.cases is not None:                              # ... and bad cases
            from lg_ros.cases import load_cases
            load_cases(options.cases)
        return options

    def scm_yaml(self) -> str:
        """The inline SCM settings as the goal's `config_yaml` ('' = none)."""
        return yaml.safe_dump(self.scm) if self.scm else ''


def _check_hang_timeout(value: float, where: str) -> None:
    """0 (no watchdog), or long enough for a few heartbeats to be missed in a row."""
    from lg_ros.nodes.diagnostics import HEARTBEAT_PERIOD
    shortest = 3 * HEARTBEAT_PERIOD
    if value != 0 and not shortest <= value < math.inf:
        raise ConfigError(f'{where}: hang_timeout must be 0 (off) or a time >= {shortest:g} s '
                          f'(three heartbeats), got {value:g}')
