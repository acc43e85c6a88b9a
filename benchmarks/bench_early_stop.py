"""What early stopping saves: the six supervised presets with and without patience.

    python benchmarks/bench_early_stop.py paths.runs_dir=/tmp/es_runs collect=paper \
        [--patience 10] [--threads 1]

Trains each preset of `navtuner train supervised --all` on the collection the overrides
name (the same `plan_training` / `run_job` the command calls), first with
`tuner.supervised.patience=PATIENCE`, then with patience null (every epoch), one after
the other so both settings see the same load, after one short warm-up training. Prints
one line per training (wall and CPU seconds, epochs run, kept epoch, the kept model's
validation loss and accuracy) and one JSON object at the end. `--threads` sets torch's
threads (1: steady timings on a shared machine; a different count can change the
floating-point sums and so the trajectory). The models under <collection>/models/ are
left as the last training wrote them.
"""

from __future__ import annotations

import argparse
import json
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("overrides", nargs="*")
    ap.add_argument("--patience", type=int, default=10)
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args()

    import torch

    from navtuner_cli.pipelines.supervised_training import plan_training, run_job
    from navtuner_cli.policy import checkpoint
    from navtuner_cli.vocab import SUPERVISED_PRESETS

    torch.set_num_threads(a.threads)
    (warm,) = plan_training([*a.overrides, "tuner=classifier_linear", "tuner.supervised.epochs=2"])
    run_job(warm, quiet=True)  # one-time costs out of the timings
    rows = []
    for preset in SUPERVISED_PRESETS:
        for patience in (a.patience, None):
            value = "null" if patience is None else patience
            (job,) = plan_training([*a.overrides, f"tuner={preset}",
                                    f"tuner.supervised.patience={value}"])  # fmt: skip
            c0, t0 = time.process_time(), time.perf_counter()
            res = run_job(job, quiet=True)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            _, meta = checkpoint.load(job.out_dir / "model.pt")
            final = meta["metrics"]
            row = {
                "preset": preset,
                "patience": patience,
                "wall_s": round(wall, 2),
                "cpu_s": round(cpu, 2),
                "epochs_run": res.epochs_run,
                "kept_epoch": res.best_epoch,
                "stop": res.stop["reason"],
                "val_loss": final.get("losses/val"),
                "val_accuracy": {
                    k.split("/")[-1]: v for k, v in final.items() if k.startswith("val/accuracy/")
                },
            }
            rows.append(row)
            print(f"{preset} patience {value}: {row['wall_s']} s, {res.stop['reason']}, "
                  f"kept epoch {res.best_epoch}, val loss {row['val_loss']}", flush=True)  # fmt: skip
    total = {
        str(p): round(sum(r["wall_s"] for r in rows if r["patience"] == p), 2)
        for p in (a.patience, None)
    }
    print(json.dumps({"threads": a.threads, "total_wall_s": total, "trainings": rows}))


if __name__ == "__main__":
    main()
