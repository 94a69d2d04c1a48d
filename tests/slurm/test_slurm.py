"""The Slurm backend against a real single-node cluster (tools/slurm-local.sh, a ctest fixture).

ctest starts the cluster before these tests and stops it after them (even when one fails);
SLURM_CONF points at it, SARAD_BINARY at the CLI, SARAD_SLURM_WORK at a directory every "node"
sees (the backend refuses /tmp).
"""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import subprocess
import time

import pytest

SOURCE = pathlib.Path(__file__).resolve().parents[2]
SARAD = os.environ["SARAD_BINARY"]
WORK = pathlib.Path(os.environ["SARAD_SLURM_WORK"])
TABLES = ["table2.csv", "table2.md", "table3.csv", "table3.md", "eval.md"]


def sarad(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([SARAD, *map(str, args)], capture_output=True, text=True, env=env, timeout=900)


def experiment(out: pathlib.Path, *extra: str, variants: str = "dqn,sarad-gp", seeds: int = 2, steps: int = 1500):
    return ["experiment", "--variants", variants, "--seeds", str(seeds), "--steps", str(steps), "--per-class", "300",
            "--eval-episodes", "3", "--configs", str(SOURCE / "configs"), "--out", str(out), *extra]


def fresh(name: str) -> pathlib.Path:
    path = WORK / name
    shutil.rmtree(path, ignore_errors=True)
    return path


def queue() -> list[str]:
    return subprocess.run(["squeue", "-h", "-o", "%i %T"], capture_output=True, text=True, check=True).stdout.split("\n")[:-1]


def wait_for_empty_queue(timeout: float = 600) -> None:
    deadline = time.monotonic() + timeout
    while queue():
        assert time.monotonic() < deadline, f"jobs still queued: {queue()}"
        time.sleep(0.5)


def rows_without_wall_time(path: pathlib.Path) -> list[str]:
    """episodes.csv's rows without the two timing columns (wall_seconds, run_seconds)."""
    return [line.rsplit(",", 2)[0] for line in path.read_text().splitlines() if line]


def test_a_slurm_experiment_equals_the_local_backend_and_reports_its_status():
    wait_for_empty_queue()
    slurm, local = fresh("slurm-tables"), fresh("local-tables")
    started = time.monotonic()
    # PPO beside the DQN variants: 4,608 steps (whole rounds of its 16 envs) hold two of its rollouts
    # (16 envs x 128 steps) and their updates
    variants = dict(variants="dqn,sarad-gp,ppo", steps=4608)
    submitted = sarad(*experiment(slurm, "--backend", "slurm", "--max-concurrent", "2", **variants))
    assert submitted.returncode == 0, submitted.stderr
    assert "submitted 6 runs" in submitted.stdout
    states = set()
    while queue():
        status = sarad("experiment", "--status", slurm)
        assert status.returncode == 0, status.stderr
        states.update(line.split("  ")[-1].split(" ")[0] for line in status.stdout.splitlines()[:-1])
        time.sleep(0.5)
    slurm_seconds = time.monotonic() - started
    assert states & {"pending", "running"}, states  # the status saw the runs before they were done
    after = sarad("experiment", "--status", slurm)
    assert after.stdout.splitlines()[-1].startswith("6/6 runs done; report:"), after.stdout
    started = time.monotonic()
    ran = sarad(*experiment(local, "--jobs", "2", **variants))
    local_seconds = time.monotonic() - started
    assert ran.returncode == 0, ran.stderr
    for name in TABLES:
        assert (slurm / name).read_bytes() == (local / name).read_bytes(), name
    print(f"\nthe 3 x 2 experiment: {slurm_seconds:.1f} s through Slurm, {local_seconds:.1f} s on the local backend")
    again = sarad(*experiment(slurm, "--backend", "slurm", **variants))
    assert again.returncode == 0 and "nothing to submit" in again.stdout, again.stdout + again.stderr


def test_a_task_stopped_by_sigterm_and_requeued_ends_as_an_uninterrupted_run():
    wait_for_empty_queue()
    slurm, local = fresh("slurm-requeue"), fresh("local-requeue")
    # 6,000 steps with a log line every 500: stopped at step 2,000, a few seconds before its end
    args = dict(variants="dqn", seeds=1, steps=6000)
    log_every = ("--set", "run.log_interval=500")
    submitted = sarad(*experiment(slurm, "--backend", "slurm", *log_every, **args))
    assert submitted.returncode == 0, submitted.stderr
    task = submitted.stdout.split("(array job ")[1].split(")")[0] + "_0"
    run = slurm / "dqn" / "seed0"
    deadline = time.monotonic() + 300
    log = slurm / "logs" / "dqn-seed0.log"
    while not (log.exists() and "step 2000/6000" in log.read_text()):
        assert time.monotonic() < deadline, "the task never got to step 2,000"
        time.sleep(0.2)
    # what the batch shell gets at preemption or 120 s before the time limit (--signal=B:TERM@120)
    subprocess.run(["scancel", "--batch", "--signal=TERM", task], check=True)
    while task in " ".join(queue()):
        assert time.monotonic() < deadline, "the task did not stop"
        time.sleep(0.2)
    stopped = json.loads((run / "summary.json").read_text())
    assert stopped["interrupted"] and 2000 <= stopped["steps"] < 6000, stopped
    subprocess.run(["scontrol", "requeue", task], check=True)
    while task not in " ".join(queue()):
        assert time.monotonic() < deadline, "the requeued task never showed in the queue"
        time.sleep(0.2)
    wait_for_empty_queue()  # Slurm holds a requeued job for cred_expire + 1 s (6 s on this cluster)
    assert sarad("experiment", "--status", slurm).stdout.startswith("0  dqn seed 0  done")
    ran = sarad(*experiment(local, "--jobs", "1", *log_every, **args))
    assert ran.returncode == 0, ran.stderr
    assert rows_without_wall_time(run / "episodes.csv") == rows_without_wall_time(local / "dqn" / "seed0" / "episodes.csv")


def test_a_failed_task_shows_as_failed_and_only_it_is_resubmitted():
    wait_for_empty_queue()
    out = fresh("slurm-failure")
    broken = out / "dqn" / "seed1" / "checkpoints"
    broken.mkdir(parents=True)
    (broken / "latest.ckpt").write_bytes(b"not a checkpoint")  # seed 1 resumes from it and fails
    submitted = sarad(*experiment(out, "--backend", "slurm", variants="dqn"))
    assert submitted.returncode == 0, submitted.stderr
    wait_for_empty_queue()
    status = sarad("experiment", "--status", out).stdout.splitlines()
    assert status[0] == "0  dqn seed 0  done"
    assert status[1].startswith("1  dqn seed 1  failed") and "not a run directory" in status[1], status
    assert not (out / "report.md").exists()
    shutil.rmtree(out / "dqn" / "seed1")
    again = sarad(*experiment(out, "--backend", "slurm", variants="dqn"))
    assert again.returncode == 0 and "submitted 1 runs" in again.stdout, again.stdout + again.stderr
    assert "#SBATCH --array=1\n" in (out / "slurm" / "runs.sbatch").read_text()
    wait_for_empty_queue()
    assert sarad("experiment", "--status", out).stdout.splitlines()[-1].startswith("2/2 runs done; report:")


def test_dry_run_scripts_are_valid_bash_with_the_array_dependency_and_signal_lines():
    out = fresh("slurm-dry-run")
    jobs_before = queue()
    done = sarad(*experiment(out, "--backend", "slurm", "--dry-run", "--partition", "debug", "--max-concurrent", "3",
                             "--time", "01:00:00", "--sbatch-arg", "--nice=10"))
    assert done.returncode == 0, done.stderr
    assert queue() == jobs_before and not (out / "slurm" / "jobs.json").exists()
    scripts = {p.name: p.read_text() for p in (out / "slurm").iterdir()}
    assert set(scripts) == {"predictors.sbatch", "runs.sbatch", "report.sbatch", "submit.sh"}
    for name in scripts:
        subprocess.run(["bash", "-n", out / "slurm" / name], check=True)
    runs = scripts["runs.sbatch"]
    for line in ["#SBATCH --array=0,1,2,3%3", "#SBATCH --signal=B:TERM@120", "#SBATCH --requeue",
                 "#SBATCH --partition=debug", "#SBATCH --time=01:00:00", "#SBATCH --nice=10"]:
        assert line + "\n" in runs, line
    assert "--dependency=afterok:$predictors runs.sbatch" in scripts["submit.sh"]
    assert "--dependency=afterany:$runs report.sbatch" in scripts["submit.sh"]


def test_bad_input_is_refused_and_nothing_is_submitted_or_overwritten(tmp_path):
    jobs_before = queue()
    relative = sarad(*experiment(pathlib.Path("relative/exp"), "--backend", "slurm"))
    assert relative.returncode == 2 and "needs an absolute path" in relative.stderr
    node_local = sarad(*experiment(tmp_path / "exp", "--backend", "slurm"))
    assert node_local.returncode == 2 and "local to each node" in node_local.stderr
    out = fresh("slurm-bad-input")
    partition = sarad(*experiment(out, "--backend", "slurm", "--partition", "gpu-nowhere"))
    assert partition.returncode == 2 and "--partition gpu-nowhere: no such partition (partitions: debug)" in partition.stderr
    no_sbatch = sarad(*experiment(out, "--backend", "slurm"), env={**os.environ, "PATH": str(tmp_path)})
    assert no_sbatch.returncode == 2 and "no sbatch on PATH" in no_sbatch.stderr
    assert not out.exists()
    assert sarad(*experiment(out, "--backend", "slurm", "--dry-run")).returncode == 0
    plan = (out / "plan.json").read_text()
    changed = sarad(*experiment(out, "--backend", "slurm", steps=2000))
    assert changed.returncode == 2 and "holds an experiment of steps 1500" in changed.stderr
    assert (out / "plan.json").read_text() == plan
    assert queue() == jobs_before
