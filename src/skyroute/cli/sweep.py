"""``skyroute sweep``: a grid of experiments on dask.distributed, with confidence intervals."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import click

from skyroute.cli._options import file_options


def _write_summaries(grid: Any, out: Path, failed: int) -> list[Path]:
    from skyroute.io.files import atomic_write_text
    from skyroute.simulation.sweep_figures import figure_option
    from skyroute.simulation.sweep_summary import (
        claims_csv,
        markdown,
        summarise_sweep,
        summary_csv,
        tally_claims,
    )

    summaries = summarise_sweep(grid, out)
    tallies = tally_claims(grid, out)
    options = grid.swept_names
    atomic_write_text(out / "summary.csv", summary_csv(summaries, options))
    atomic_write_text(out / "claims.csv", claims_csv(tallies, options))
    atomic_write_text(out / "report.md", markdown(grid, summaries, tallies, failed))
    written = [out / "summary.csv", out / "claims.csv", out / "report.md"]
    if summaries:
        for option in options:
            written.append(figure_option(grid, summaries, option, out / f"fig_{option}.png"))
    return written


WAIT_FOR_WORKERS_S = 120
"""How long ``--workers N`` waits for N workers to join a running scheduler [s]."""


def require_sweep() -> None:
    """Fail with one line if the ``sweep`` extra (dask.distributed, pyarrow) is missing."""
    import importlib.util

    from skyroute.errors import ValidationError

    missing = [n for n in ("distributed", "pyarrow") if importlib.util.find_spec(n) is None]
    if missing:
        raise ValidationError(
            f"sweep: {', '.join(missing)} not installed; install the sweep extra: "
            'pip install "skyroute[sweep]"'
        )


@click.command("sweep")
@click.argument("grid_file", metavar="GRID.toml", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", required=True, metavar="DIR", help="Folder of the sweep.")
@click.option(
    "--scheduler",
    default="local",
    show_default=True,
    help="'local' (a new cluster on this machine) or the address of a running scheduler "
    "(tcp://HOST:PORT).",
)
@click.option(
    "--workers",
    type=click.IntRange(min=1, max=1024),
    default=None,
    help="Local cluster: worker processes (default: one per core). With --scheduler: wait "
    "until this many workers have joined.",
)
def sweep_cmd(grid_file: str, out_dir: str, scheduler: str, workers: int | None) -> None:
    """Run every cell (setting x seed) of GRID.toml as a dask task; resume what is in DIR.

    Writes DIR/results (Parquet, one partition per cell), summary.csv (mean and 95 %
    bootstrap interval over seeds per setting and planner), claims.csv, report.md and one
    figure per swept option. Cells already complete in DIR are skipped; a failed cell is
    reported and the others go on.
    """
    from skyroute.simulation.sweep import (
        elapsed,
        local_client,
        pending_cells,
        prepare_folder,
        run_sweep,
    )
    from skyroute.simulation.sweep_grid import load_grid

    with file_options(("GRID.toml", grid_file, "a TOML sweep grid (README: Sweeps)")):
        grid = load_grid(grid_file)
    out = Path(out_dir)
    if not out_dir.strip() or out.resolve() == Path.cwd().resolve():
        raise click.UsageError(f"--out {out_dir!r}: give a folder of its own for the sweep")
    if scheduler != "local" and not scheduler.startswith(("tcp://", "tls://")):
        raise click.UsageError(
            f"--scheduler: got {scheduler!r}, expected 'local' or tcp://HOST:PORT"
        )
    require_sweep()
    prepare_folder(out)  # refuses a foreign folder before any work starts
    t0 = time.perf_counter()
    client: Any = None
    if not pending_cells(grid, out):
        pass  # everything is complete: no cluster needed, only the summaries are rewritten
    elif scheduler == "local":
        client = local_client(workers)
    else:
        from distributed import Client

        try:
            client = Client(scheduler, timeout="20s")  # type: ignore[no-untyped-call]
        except OSError as exc:
            raise click.UsageError(f"--scheduler {scheduler}: cannot connect ({exc})") from exc
        if workers is not None:
            try:
                client.wait_for_workers(workers, timeout=WAIT_FOR_WORKERS_S)
            except TimeoutError as exc:
                joined = len(client.scheduler_info().get("workers", {}))
                client.close()
                raise click.UsageError(
                    f"--workers {workers}: only {joined} worker(s) joined {scheduler} within "
                    f"{WAIT_FOR_WORKERS_S} s"
                ) from exc
    total = len(grid.cells())
    interactive = sys.stderr.isatty()

    def on_done(cell: Any, error: str | None, n: int, todo: int) -> None:
        shown = ", ".join(f"{k}={v}" for k, v in cell.setting if k in grid.swept_names)
        state = f"FAILED: {error}" if error else "done"
        end = "\r" if interactive and not error else "\n"
        click.echo(
            f"[{n}/{todo}] cell {cell.cell_id} ({shown or 'fixed'}, seed {cell.seed}) {state}"
            f"  {elapsed(t0):.0f} s",
            err=True,
            nl=False,
        )
        click.echo(end, err=True, nl=False)

    try:
        outcome = run_sweep(grid, out, client, on_done=on_done)
    finally:
        if client is not None:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None and scheduler == "local":
                cluster.close()
    written = _write_summaries(grid, out, len(outcome.failed))
    click.echo(
        f"{total} cells: {len(outcome.ran)} run, {len(outcome.skipped)} already complete, "
        f"{len(outcome.failed)} failed; wrote {len(written)} summary files to {out}/ "
        f"in {elapsed(t0):.1f} s"
    )
    for cid, err in sorted(outcome.failed.items()):
        click.echo(f"error: cell {cid} failed: {err}", err=True)
    if outcome.failed:
        sys.exit(1)
