"""Mutation score of ``sim_core``, the file writers and ``observe``'s tracing, by groups of modules
(mutmut 3).

mutmut plants one small change ("mutant") at a time and runs the tests that call
the changed function; a mutant no test notices survived. Everything at once is
about 12,800 mutants (observe's 4,207 among them), so the modules are split into groups, each run in its own
copy of the tree with only the test files that guard it (``GROUPS``)::

    python bench/mutation.py prepare engine        # copy HEAD to WORK/engine, scope setup.cfg
    python bench/mutation.py run engine            # every mutant of the group
    python bench/mutation.py run scene --sample 0.1 --seed 16   # a seeded 10 % per module
    python bench/mutation.py verify rod tests/test_new.py ...   # new tests vs the survivors
    python bench/mutation.py score                 # the table docs/testing.md shows

``WORK`` is ``--work`` (default ``/tmp/mfcr-mutation``). A sample is drawn per
module from the mutants the group's earlier runs have not run, and is stored as
``WORK/GROUP-sample.txt`` (names) and ``GROUP-sample.json`` (how many were
waiting per module). ``score`` treats what was run before the sample as a census
and scales the sample to the rest of its module (a stratified estimate), with a
seeded bootstrap interval. ``verify`` runs test files written after a run
against that run's survivors and "no tests" mutants, one fork per mutant, and
records which of them the new tests kill. Equivalent mutants (no input can tell
them from the code) are listed with a reason in ``docs/mutation-equivalents.tsv``
and leave the score's denominator.

Needs the pinned tool: ``pip install -r requirements-mutation.txt``.
"""

from __future__ import annotations

import argparse
import collections
import json
import math
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EQUIVALENTS = ROOT / "docs" / "mutation-equivalents.tsv"

CORE_TESTS = (
    "model/test_model_rules_against_hand_answers.py",
    "model/readings/test_plain_and_compiled_engines_agree_bitwise.py",
    "model/test_engine_invariants_on_random_pushes.py",
    "model/test_paper_scenes_run_to_rest.py",
)
GROUPS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "engine": (
        ("relax", "push", "params", "net", "path", "roles", "runner", "chain", "engines"),
        (
            *CORE_TESTS,
            "model/readings/test_net_reading_update_and_deadband.py",
            "model/readings/test_compiled_kernel_equals_plain_path.py",
            "studies/test_shape_distance_by_hand.py",
            "sandbox/test_sandbox_undo_redo_every_action.py",
            "studies/test_planner_and_fitter_objective_terms.py",
            "files/test_failed_writes_never_cost_a_file.py",
            "commands/test_result_json_and_csv_content.py",
            "errors/test_bad_input_travels_as_typed_errors.py",
            "errors/test_input_error_is_one_readable_line.py",
            "model/test_paper_claims_per_reading.py",
            "model/readings/test_engine_by_name_with_and_without_numba.py",
            "model/readings/test_net_plan_rows_by_hand.py",
            "model/readings/test_follow_plan_rows_by_hand.py",
            "rod/test_rod_run_without_rod_block_is_refused.py",
            "model/test_run_scene_frames_and_callbacks.py",
            "model/test_spring_lengths_and_deadband_excess.py",
            "model/test_push_stop_rules.py",
            "model/test_polyline_resampling_into_points.py",
            "model/test_stress_path_walk_by_hand.py",
            "model/readings/test_net_refuses_an_unstable_alpha.py",
            "model/test_model_params_checks_at_each_edge.py",
        ),
    ),
    "scene": (
        (
            "scene",
            "csv_rows",
            "csv_shapes",
            "track_csv",
            "targets",
            "userfile",
            "json_errors",
            "errors",
            "atomic",
            "assets",
            "budget",
            "engine_choice",
            "headless/reports/export.py",
            "headless/output/staging.py",
            "sandbox/files.py",
        ),
        (
            "files/test_scene_file_format_and_round_trips.py",
            "files/test_scene_file_names_wrong_json_values.py",
            "files/test_scene_file_any_json_loads_or_refuses.py",
            "errors/test_input_error_is_one_readable_line.py",
            "files/test_json_slip_reported_at_its_line.py",
            "errors/test_bad_input_travels_as_typed_errors.py",
            "model/test_paper_scenes_run_to_rest.py",
            "files/test_csv_shapes_values_and_messages.py",
            "files/test_user_file_faults_are_one_line.py",
            "files/test_failed_writes_never_cost_a_file.py",
            "commands/test_result_json_and_csv_content.py",
            "sandbox/test_sandbox_session_recovery_and_state_places.py",
            "commands/test_import_track_command.py",
            "studies/test_scale_limits.py",
            "files/test_scene_file_refuses_bad_fields.py",
            "files/test_scene_file_saved_fields_and_layout.py",
            "files/test_track_csv_values_and_rejections.py",
            "files/test_csv_row_comments_hints_and_long_cells.py",
            "files/test_user_file_places_and_names.py",
            "files/test_json_syntax_error_line_at_text_ends.py",
            "studies/test_engine_auto_choice_and_target_names.py",
            "studies/test_work_budget_estimate_by_hand.py",
            "errors/test_error_line_stays_short_and_printable.py",
            "files/test_user_file_size_cap_and_whole_file_faults.py",
            "files/test_umask_read_without_changing_it.py",
            "files/test_atomic_write_temporaries_live_and_dead.py",
            "rod/test_rod_push_in_result_json.py",
        ),
    ),
    "rod": (
        ("rod_energy", "rod_params", "rod_push", "rod_solver", "compare"),
        (
            "rod/test_rod_against_beam_mechanics.py",
            "rod/test_rod_invariants_on_random_pushes.py",
            "commands/test_rod_reference_in_commands.py",
            "rod/test_rod_block_refuses_bad_values.py",
            "studies/test_rod_comparison_in_process.py",
            "rod/test_rod_step_energy_by_hand.py",
            "rod/test_rod_newton_stopping_rules.py",
            "rod/test_rod_layout_by_hand.py",
        ),
    ),
    "plan": (
        ("plan", "fit", "metrics", "batch", "executors", "plan_setup", "workers"),
        (
            "commands/test_plan_command_reaches_letters.py",
            "studies/test_fit_recovers_parameters.py",
            "studies/test_planner_and_fitter_objective_terms.py",
            "studies/test_shape_distance_by_hand.py",
            "commands/test_sweep_table_and_streamed_files.py",
            "commands/test_sweep_summary_figure.py",
            "commands/test_sweep_command_files_order_errors.py",
            "commands/test_sweep_over_readings.py",
            "studies/test_fit_under_net_stays_stable.py",
            "model/test_model_rules_against_hand_answers.py",
            "studies/test_planner_driven_points.py",
            "studies/test_planner_first_guesses_by_hand.py",
            "studies/test_sweep_variants_and_material_route.py",
            "execution/test_pool_workers_ignore_ctrl_c_and_die_with_parent.py",
            "execution/test_local_executor_results_by_index.py",
            "studies/test_shape_distance_kd_tree_is_bitwise.py",
            "studies/test_fit_rest_length_search_range.py",
        ),
    ),
    # The tracing modules; the fast tier only (the run forks per mutant): "-m", "not slow"
    # pass to pytest as they are, so the stats run maps no slow test to a function.
    "observe": (
        tuple(
            f"observe/{m}.py"
            for m in (
                "trace",
                "candidates",
                "centreline",
                "ridge_detect",
                "flatten",
                "faint_line",
                "scale_bar",
                "scale",
                "skeleton_graph",
                "skeleton_paths",
                "pixels",
                "shapes",
                "preview",
            )
        ),
        (
            "-m",
            "not slow",
            "observe/test_trace_keeps_whole_filaments.py",
            "observe/test_noise_free_images_are_traced.py",
            "observe/test_trace_filament_centrelines.py",
            "observe/test_trace_light_faint_and_scale_bars.py",
            "observe/test_trace_rules_and_messages_at_their_edges.py",
            "observe/test_preview_bars_and_paths_by_hand.py",
            "observe/test_centreline_steps_by_hand.py",
            "observe/test_flatten_steps_by_hand.py",
        ),
    ),
}
"""Group name -> (modules mutated: bare names are ``sim_core/NAME.py``; test files run, and
pytest options, which begin with "-" or follow one, passed as they are)."""


def test_args(tests: tuple[str, ...]) -> list[str]:
    """The group's pytest arguments: test files as ``tests/NAME``, options (and an option's
    value, the entry after a bare ``-m``) as they are."""
    out: list[str] = []
    for i, t in enumerate(tests):
        is_option = t.startswith("-") or (i > 0 and tests[i - 1] in ("-m", "-k"))
        out.append(t if is_option else f"tests/{t}")
    return out


KILLS = ("1", "3", "timeout")
"""verify results that count as a kill: a test failed, pytest's internal error, a time-out."""


def module_path(name: str) -> str:
    """``relax`` -> ``sim_core/model/readings/sweeps.py``; a path with a slash is kept."""
    return name if "/" in name else f"sim_core/{name}.py"


def scoped_setup_cfg(text: str, modules: tuple[str, ...], tests: tuple[str, ...]) -> str:
    """``setup.cfg`` with ``only_mutate`` and the test selection replaced by the group's."""
    text = re.sub(
        r"only_mutate =\n(    .*\n)+",
        "only_mutate =\n" + "".join(f"    {module_path(m)}\n" for m in modules),
        text,
    )
    return re.sub(
        r"pytest_add_cli_args_test_selection =\n(    .*\n)+",
        "pytest_add_cli_args_test_selection =\n" + "".join(f"    {t}\n" for t in test_args(tests)),
        text,
    )


def prepare(work: Path, group: str) -> Path:
    """Export HEAD into ``work/group`` (no git needed there) with a scoped setup.cfg."""
    modules, tests = GROUPS[group]
    missing = [t for t in test_args(tests) if t.startswith("tests/") and not (ROOT / t).exists()]
    if missing:
        sys.exit(f"error: {group}: test files not found: {', '.join(missing)}")
    dst = work / group
    shutil.rmtree(dst, ignore_errors=True)
    dst.mkdir(parents=True)
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", "HEAD"], check=True, capture_output=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(dst)], input=archive, check=True)
    # A git worktree has no .venv of its own: then the venv running this script.
    venv = ROOT / ".venv" if (ROOT / ".venv").exists() else Path(sys.prefix)
    (dst / ".venv").symlink_to(venv)
    cfg = dst / "setup.cfg"
    cfg.write_text(scoped_setup_cfg(cfg.read_text(), modules, tests))
    return dst


def verdicts(group_dir: Path) -> dict[str, tuple[str, int | None]]:
    """Mutant name -> (module file, mutmut exit code or None when not run yet)."""
    out: dict[str, tuple[str, int | None]] = {}
    for meta in (group_dir / "mutants").glob("**/*.meta"):
        module = str(meta.relative_to(group_dir / "mutants"))[: -len(".meta")]
        for name, code in json.loads(meta.read_text()).get("exit_code_by_key", {}).items():
            out[name] = (module, code)
    return out


def generate(group_dir: Path) -> None:
    """Write the group's mutants (and their .meta files) without running any.

    Calls the steps ``mutmut run`` begins with (mutmut 3.10, pinned)."""
    code = (
        "from mutmut.__main__ import copy_src_dir, copy_also_copy_files, setup_source_paths, "
        "store_lines_covered_by_tests, create_mutants\n"
        "from mutmut.mutation.trampoline import set_mutant_under_test\n"
        "import os\nset_mutant_under_test('mutant_generation')\n"
        "os.makedirs('mutants', exist_ok=True)\n"
        "copy_src_dir(); copy_also_copy_files(); setup_source_paths()\n"
        "store_lines_covered_by_tests(); create_mutants(os.cpu_count() or 2)\n"
    )
    subprocess.run([str(group_dir / ".venv" / "bin" / "python"), "-c", code], cwd=group_dir, check=True)


def draw_sample(group_dir: Path, fraction: float, seed: int) -> list[str]:
    """A seeded ``fraction`` of each module's mutants not run yet; stored beside the group."""
    waiting: dict[str, list[str]] = collections.defaultdict(list)
    for name, (module, code) in verdicts(group_dir).items():
        if code is None:
            waiting[module].append(name)
    rng = random.Random(seed)
    names: list[str] = []
    plan: dict[str, tuple[int, int]] = {}
    for module in sorted(waiting):
        pool = sorted(waiting[module])
        k = math.ceil(fraction * len(pool))
        names += rng.sample(pool, k)
        plan[module] = (len(pool), k)
    base = group_dir.parent / group_dir.name
    Path(f"{base}-sample.txt").write_text("\n".join(names) + "\n")
    # What was waiting is not census, even if a later, smaller sample leaves some of it run.
    Path(f"{base}-pending.txt").write_text("\n".join(sorted(n for v in waiting.values() for n in v)) + "\n")
    Path(f"{base}-sample.json").write_text(
        json.dumps({"fraction": fraction, "seed": seed, "modules": plan}, indent=1)
    )
    return names


def run(work: Path, group: str, sample: float | None, seed: int, children: int) -> int:
    """Run the group's mutants (all, or a seeded sample of those not run yet)."""
    group_dir = work / group
    if not group_dir.exists():
        prepare(work, group)
    names: list[str] = []
    if sample is not None:
        generate(group_dir)
        names = draw_sample(group_dir, sample, seed)
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy"}
    cmd = [str(group_dir / ".venv" / "bin" / "mutmut"), "run", "--max-children", str(children), *names]
    return subprocess.run(cmd, cwd=group_dir, env=env).returncode


def _run_forked(name: str, args: list[str], limit_s: float) -> str:
    """Run pytest with ``args`` in a forked child under mutant ``name`` ("" for none); its exit
    code as text, or ``"timeout"`` after ``limit_s`` seconds."""
    import pytest
    from mutmut.mutation import trampoline

    pid = os.fork()
    if pid == 0:
        trampoline.set_mutant_under_test(name)
        # Silence the child at the descriptors: tests that fork pool workers need real files.
        quiet = os.open(os.devnull, os.O_WRONLY)
        os.dup2(quiet, 1)
        os.dup2(quiet, 2)
        # A job started in the background inherits SIGINT ignored; the tests expect Python's default.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        os._exit(int(pytest.main(args)))
    start = time.monotonic()
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return str(os.waitstatus_to_exitcode(status))
        if time.monotonic() - start > limit_s:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            return "timeout"
        time.sleep(0.02)


def verify(
    work: Path,
    group: str,
    tests: list[str],
    limit_s: float,
    deselect: list[str] | None = None,
    only: str = "",
) -> None:
    """Run ``tests`` (copied into the group's tree) against its survivors and no-tests mutants.

    One fork per mutant from a process that imported the code once; results are
    appended to ``WORK/GROUP-verify.txt`` (``name<TAB>exit code``). The tests must
    pass with no mutant first."""
    group_dir = work / group
    mutants = group_dir / "mutants"
    for t in tests:
        shutil.copy(ROOT / t, mutants / t)
    names = [n for n, (_m, code) in sorted(verdicts(group_dir).items()) if code in (0, 33) and only in n]
    os.chdir(mutants)
    sys.path.insert(0, str(mutants))
    os.environ["SDL_VIDEODRIVER"] = "dummy"

    # A test of a fix made after the run fails on the run's code: deselect it (say so).
    args = ["-x", "-q", "-p", "no:cacheprovider", "-W", "ignore", *tests]
    args += [f"--deselect={node}" for node in deselect or ()]

    def one(name: str) -> str:
        return _run_forked(name, args, limit_s)

    if one("") != "0":
        sys.exit(f"error: {group}: the new tests fail with no mutant; fix them first")
    out_path = work / f"{group}-verify.txt"
    # A mutant already killed is not run again; one that survived other tests is.
    lines = out_path.read_text().splitlines() if out_path.exists() else []
    seen = {name for name, _, code in (line.partition("\t") for line in lines) if code in KILLS}
    with out_path.open("a") as out:
        for name in names:
            if name not in seen:
                out.write(f"{name}\t{one(name)}\n")
                out.flush()


def read_equivalents(path: Path = EQUIVALENTS) -> dict[str, str]:
    """Mutant name -> why no input can tell it from the code."""
    if not path.exists():
        return {}
    rows = (
        line.split("\t", 1)
        for line in path.read_text().splitlines()
        if line.strip() and not line.startswith("#")
    )
    return {row[0].strip(): (row[1] if len(row) > 1 else "") for row in rows}


COLUMNS = ("killed", "survived", "no tests", "equivalent")


def collect(work: Path, extra: list[Path]) -> tuple[dict, dict, dict, list[str]]:
    """The verdicts of every group, with verify results and supplement runs applied.

    Returns (census counts per module, sampled verdicts per module, mutants waiting
    per module when the sample was drawn, surviving names)."""
    base: dict[str, tuple[str, int | None]] = {}
    sample: set[str] = set()
    waiting_n: collections.Counter[str] = collections.Counter()
    waiting: set[str] = set()
    for group in GROUPS:
        group_dir = work / group
        if not group_dir.exists():
            continue
        base.update(verdicts(group_dir))
        sample_file = work / f"{group}-sample.txt"
        if sample_file.exists():
            sample |= set(sample_file.read_text().split())
            info = json.loads((work / f"{group}-sample.json").read_text())
            for module, (n_waiting, _k) in info["modules"].items():
                waiting_n[module] += n_waiting
            pending = work / f"{group}-pending.txt"
            if pending.exists():
                waiting |= set(pending.read_text().split())
        verify_file = work / f"{group}-verify.txt"
        if verify_file.exists():
            extra = [*extra, verify_file]
    for source in extra:
        if source.is_file():
            for line in source.read_text().splitlines():
                name, _, code = line.partition("\t")
                if name in base and base[name][1] in (0, 33) and code in KILLS:
                    base[name] = (base[name][0], 1)
        else:  # a supplement run: another selection of tests over the same mutants
            for name, (_module, code) in verdicts(source).items():
                if name in base and base[name][1] in (0, 33) and code is not None:
                    base[name] = (base[name][0], code)
    equivalents = read_equivalents()
    census: dict[str, collections.Counter[str]] = collections.defaultdict(collections.Counter)
    sampled: dict[str, list[str]] = collections.defaultdict(list)
    survivors: list[str] = []
    for name, (module, code) in base.items():
        state = (
            "not run"
            if code is None
            else ("equivalent" if name in equivalents else "survived")
            if code == 0
            else "no tests"
            if code == 33
            else "killed"
        )
        if state == "survived":
            survivors.append(name)
        if name in sample:
            sampled[module].append(state)
        elif state != "not run" and name not in waiting:
            census[module][state] += 1
    return census, sampled, dict(waiting_n), sorted(survivors)


def estimate(
    census: collections.Counter, sampled: list[str], waiting: int, rng: random.Random | None = None
) -> dict[str, float]:
    """A module's counts: its census plus its sample scaled to the mutants it stands for."""
    counts = {c: float(census[c]) for c in COLUMNS}
    ran = [s for s in sampled if s != "not run"]
    if ran and waiting:
        pick = ran if rng is None else [rng.choice(ran) for _ in ran]
        for state in pick:
            counts[state] += waiting / len(ran)
    return counts


def killed_share(counts: list[dict[str, float]]) -> float:
    """Killed / (killed + survived + no tests), in %."""
    killed = sum(c["killed"] for c in counts)
    total = sum(c["killed"] + c["survived"] + c["no tests"] for c in counts)
    return 100.0 * killed / total if total else math.nan


def score(work: Path, extra: list[Path]) -> None:
    """Print the per-module table and the whole score with a 95 % bootstrap interval."""
    census, sampled, waiting, survivors = collect(work, extra)
    modules = sorted(set(census) | set(sampled))
    print("| module | " + " | ".join(COLUMNS) + " | sampled | killed of non-equivalent |")
    print("| --- |" + " --- |" * (len(COLUMNS) + 2))
    rows = []
    for m in modules:
        c = estimate(census[m], sampled.get(m, []), waiting.get(m, 0))
        rows.append(c)
        ran = sum(1 for s in sampled.get(m, []) if s != "not run")
        drawn = f"{ran} of {waiting[m]}" if waiting.get(m) else "all run"
        cells = " | ".join(f"{c[k]:.0f}" for k in COLUMNS)
        print(f"| {m} | {cells} | {drawn} | {killed_share([c]):.1f} % |")
    rng = random.Random(16)
    boots = sorted(
        killed_share([estimate(census[m], sampled.get(m, []), waiting.get(m, 0), rng) for m in modules])
        for _ in range(2000)
    )
    total = {k: sum(r[k] for r in rows) for k in COLUMNS}
    cells = " | ".join(f"**{total[k]:.0f}**" for k in COLUMNS)
    print(
        f"| **total** | {cells} | | **{killed_share(rows):.1f} %** "
        f"(95 %: {boots[50]:.1f} to {boots[1949]:.1f}) |"
    )
    not_run = sum(s == "not run" for v in sampled.values() for s in v)
    print(
        f"{len(survivors)} survivors (WORK/survivors.txt); {not_run} sampled mutants not run yet",
        file=sys.stderr,
    )
    (work / "survivors.txt").write_text("\n".join(survivors) + "\n")


def main(argv: list[str] | None = None) -> int:
    """Command line: prepare / run / verify / score."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--work", type=Path, default=Path("/tmp/mfcr-mutation"), help="where the copies go")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("prepare")
    p.add_argument("group", choices=GROUPS)
    p = sub.add_parser("run")
    p.add_argument("group", choices=GROUPS)
    p.add_argument(
        "--sample", type=float, help="run this seeded fraction (0-1] of each module's waiting mutants"
    )
    p.add_argument("--seed", type=int, default=16)
    p.add_argument("--children", type=int, default=2, help="mutants run at once")
    p = sub.add_parser("verify")
    p.add_argument("group", choices=GROUPS)
    p.add_argument("tests", nargs="+", help="test files (paths from the repository root)")
    p.add_argument("--limit-s", type=float, default=60.0, help="a mutant taking longer counts as killed")
    p.add_argument("--deselect", action="append", help="a test node id left out (a fix newer than the run)")
    p.add_argument("--only", default="", help="only mutants whose name holds this (e.g. files.scene.)")
    p = sub.add_parser("score")
    p.add_argument("extra", nargs="*", type=Path, help="supplement run folders or verify result files")
    args = parser.parse_args(argv)
    if args.command == "prepare":
        print(prepare(args.work, args.group))
    elif args.command == "run":
        if args.sample is not None and not 0 < args.sample <= 1:
            parser.error(f"--sample: expected a fraction in (0, 1], got {args.sample}")
        return run(args.work, args.group, args.sample, args.seed, args.children)
    elif args.command == "verify":
        verify(args.work, args.group, args.tests, args.limit_s, args.deselect, args.only)
    else:
        score(args.work, args.extra)
    return 0


if __name__ == "__main__":
    sys.exit(main())
