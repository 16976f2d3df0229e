"""Glue between the Snakemake workflow and the package (architecture.md, "What users do").

The Snakefile and the scripts in ``analysis/scripts/`` stay thin; what they need beyond the
analysis and plotting functions lives here, so that it can be tested without Snakemake:

- :func:`charge_label`: the charge factor as it appears in paths (``results/q~1.0/...``);
- :func:`check_config`: the whole workflow configuration checked by the package (the ``kmc``
  section by :func:`pyhybrid.config.parse_config`, the ``analysis`` section for what a JSON
  schema cannot express);
- :func:`job_config`: the ``kmc`` section one ``evolve`` job runs with;
- :func:`logged`: send a script's output and log records to its Snakemake log file.

Physics: none here; the sections of physics.md are cited where the data they handle is made.
"""

from __future__ import annotations

import contextlib
import logging
import sys
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from .config import SECTION, ConfigError, KMCConfig, charge_key, parse_config

__all__ = [
    "charge_label",
    "charge_labels",
    "check_config",
    "job_config",
    "job_config_yaml",
    "logged",
]


def charge_label(q: float) -> str:
    """The charge factor q / q_ref as written in paths and legends.

    Three decimals at most, trailing zeros dropped but one decimal kept: 1 -> ``"1.0"``,
    0.9 -> ``"0.9"``, 0.95 -> ``"0.95"``.  It is built from the seed key round(1000 q) of
    :func:`pyhybrid.config.charge_key`, so distinct configured charges (which have distinct
    keys) get distinct labels, and a label names the same ensemble as the seed.

    Raises
    ------
    ValueError
        If ``q`` is negative or not finite.
    """
    k = charge_key(q)
    if k < 0:
        raise ValueError(f"charge factor must be >= 0, got {q!r}")
    whole, frac = divmod(k, 1000)
    digits = f"{frac:03d}".rstrip("0") or "0"
    return f"{whole}.{digits}"


def charge_labels(charges: Sequence[float]) -> dict[str, float]:
    """``{charge_label(q): q}`` in the configured order (labels are unique, see
    :func:`charge_label`)."""
    out = {charge_label(q): float(q) for q in charges}
    if len(out) != len(charges):
        raise ConfigError(f"config key '{SECTION}.charges' has charge factors that share a "
                          f"label: {list(charges)}")  # fmt: skip
    return out


def _analysis_window(analysis: Mapping[str, Any], t_end: float) -> None:
    conv = analysis.get("convergence") or {}
    t_min = conv.get("t_min_yr", 0.0)
    t_max = conv.get("t_max_yr")
    if t_min is not None and t_min >= t_end:
        raise ConfigError(f"config key 'analysis.convergence.t_min_yr' must be < kmc.t_end_yr = "
                          f"{t_end:g}, got {t_min!r}")  # fmt: skip
    if t_max is not None and t_min is not None and t_max <= t_min:
        raise ConfigError("config key 'analysis.convergence.t_max_yr' must be > "
                          f"'analysis.convergence.t_min_yr' = {t_min!r}, "
                          f"got {t_max!r}")  # fmt: skip
    asd = analysis.get("asd") or {}
    head, tail = asd.get("head_max_mean_factor"), asd.get("tail_min_mean_factor")
    if head is not None and tail is not None and tail < head:
        raise ConfigError("config key 'analysis.asd.tail_min_mean_factor' must be >= "
                          f"'analysis.asd.head_max_mean_factor' = {head!r}, "
                          f"got {tail!r}")  # fmt: skip


def _velocity_map(analysis: Mapping[str, Any]) -> None:
    vm = (analysis.get("figures") or {}).get("velocity_map") or {}
    lo, hi = vm.get("tau_min_s"), vm.get("tau_max_s")
    if lo is not None and hi is not None and not hi > lo:
        raise ConfigError("config key 'analysis.figures.velocity_map.tau_max_s' must be > "
                          f"tau_min_s = {lo!r}, got {hi!r}")  # fmt: skip


def _outcome_bins(analysis: Mapping[str, Any]) -> None:
    from .analysis.outcomes import check_bin_edges

    oc = analysis.get("outcomes") or {}
    for key, positive in (("size_bins", True), ("speed_bins_d_per_tau", False)):
        if oc.get(key) is not None:
            try:
                check_bin_edges(oc[key], key, positive=positive)
            except ValueError as exc:
                raise ConfigError(f"config key 'analysis.outcomes.{key}': {exc}") from None


def check_config(config: Mapping[str, Any]) -> KMCConfig:
    """Check a workflow configuration with the package's own rules (after the JSON schema).

    The ``kmc`` section is validated by :func:`pyhybrid.config.parse_config` (every key,
    the same checks as ``python -m pyhybrid evolve``); of the ``analysis`` section, what
    the schema cannot state (fit windows inside the run, bin edges of the outcome maps
    increasing).

    Returns
    -------
    KMCConfig
        The validated ``kmc`` section.

    Raises
    ------
    ConfigError
        Naming the offending key.
    """
    if not isinstance(config, Mapping):
        raise ConfigError(f"the configuration must be a mapping, got {type(config).__name__}")
    kmc = parse_config(config.get(SECTION))
    charge_labels(kmc.charges)
    _analysis_window(config.get("analysis") or {}, kmc.t_end_yr)
    _velocity_map(config.get("analysis") or {})
    _outcome_bins(config.get("analysis") or {})
    return kmc


def job_config(kmc: KMCConfig, charge: float, population: int) -> dict[str, Any]:
    """The ``kmc`` section one ``evolve`` job runs with: the validated configuration with
    ``charges = [charge]`` and ``populations = population + 1``.

    Neither key changes what the job computes (its random numbers come from
    ``SeedSequence([seed, round(1000 q), population])``, architecture.md, Determinism), but
    both are part of what the job is compared against when Snakemake decides what to rerun.
    Reducing them to the job's own charge and index makes adding a charge or more
    populations to the configuration leave the finished populations alone.
    """
    q = kmc.check_run(charge, population)
    data = kmc.to_dict()
    data["charges"] = [q]
    data["populations"] = int(population) + 1
    return data


def job_config_yaml(kmc: KMCConfig, charge: float, population: int) -> str:
    """:func:`job_config` as the text of a config file (``kmc:`` section only)."""
    text = yaml.safe_dump({SECTION: job_config(kmc, charge, population)}, sort_keys=False)
    return str(text)


@contextlib.contextmanager
def logged(path: str | Path | None, level: int = logging.INFO) -> Iterator[logging.Logger]:
    """Send stdout, stderr and log records to ``path`` (a Snakemake ``log:`` file) while the
    block runs; an exception is logged with its traceback and re-raised.  ``None``: leave
    the streams alone (for use outside Snakemake)."""
    log = logging.getLogger("pyhybrid.workflow")
    if path is None:
        yield log
        return
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with open(p, "a", buffering=1) as fh:
        handler = logging.StreamHandler(fh)
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
        root = logging.getLogger()
        old_level = root.level
        root.addHandler(handler)
        root.setLevel(level)
        try:
            with contextlib.redirect_stdout(fh), contextlib.redirect_stderr(fh):
                try:
                    yield log
                except BaseException:
                    log.exception("failed")
                    raise
        finally:
            root.removeHandler(handler)
            root.setLevel(old_level)
            sys.stdout.flush()
