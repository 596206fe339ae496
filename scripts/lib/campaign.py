"""Tasks of `hddsim bench-case`, run on local cores or a Dask cluster, with a journal for resume.

Shared by scripts/benchmark (its task list) and scripts/campaign (a campaign file's task list);
docs/campaigns.md. A task is a dict with at least `task_id` (its key: unique in the list),
`args` (the bench-case arguments) and `duration_s` (simulated seconds, for the ETA).

    results = run_tasks(hddsim, tasks, out_dir, jobs=2)                 # local worker processes
    results = run_tasks(hddsim, tasks, out_dir, scheduler="tcp://h:8786")  # a Dask cluster

Every task runs the same engine: the hddsim binary, on the worker (worker_hddsim: its path
there, default the same path). Each result carries the SHA-256 of the binary that produced it;
a row of another binary is an error, not a result (same numbers wherever a task runs). A task's
row ends in run_hash, the trajectory's hash (hddsim bench-case --run-hash).

Tasks go to the workers in batches (batch: tasks per hddsim process; 0: about a simulated second
each, execute_batch), each task still its own row, its own result and its own refusal.

Failures: hddsim refusing a task (exit 1 or 2: bad parameter, bad scenario) is final at once
(it would refuse again); anything else (a crash, a signal, a timeout, a worker lost) is retried
`retries` times (Dask: retries= of submit, and the scheduler reruns the tasks of a lost worker),
then final. A final failure is returned in `failed` (task id -> the error), never dropped.
Finished tasks are appended to OUT/results.journal as they arrive; a rerun skips them.
"""
import concurrent.futures
import hashlib
import os
import socket
import subprocess
import sys
import time
import types
import uuid

JOURNAL = "results.journal"


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def binary_hash(path):
    """sha256 of a binary, cached per process (by path, size and mtime). The cache lives in
    sys.modules: on a Dask worker this module arrives by value with every task, so a module global
    would start empty each time (and hashing the ASan build, 130 MB, takes a good part of a second)."""
    cache = sys.modules.setdefault("_hddsim_binary_hashes", types.ModuleType("_hddsim_binary_hashes")).__dict__
    st = os.stat(path)
    key = (path, st.st_size, st.st_mtime_ns)
    if key not in cache:
        cache[key] = sha256(path)
    return cache[key]


class TransientError(RuntimeError):
    """A task failure another attempt may not repeat (crash, signal, timeout)."""


def execute(hddsim, args, timeout_s=None):
    """Runs one task where it is called (a local pool process or a Dask worker). Returns a dict:
    ok (bool), row (the metrics row, with run_hash) or error, binary (sha256 of hddsim), host.
    Raises TransientError for failures worth retrying."""
    host = f"{socket.gethostname()}:{os.getpid()}"  # one worker process
    try:
        binary = binary_hash(hddsim)
    except OSError as e:
        return dict(ok=False, error=f"{host}: hddsim {hddsim}: {e.strerror}", binary="", host=host)
    cmd = [hddsim, "bench-case", "--run-hash"] + list(args)
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        raise TransientError(f"{host}: hddsim bench-case {' '.join(args)}: no result within {timeout_s} s")
    if r.returncode in (1, 2):  # refused / bad input: the same arguments are refused again
        err = r.stderr.strip().replace("\n", " | ") or f"exit status {r.returncode}"
        return dict(ok=False, error=f"hddsim bench-case refused (exit {r.returncode}): {err}", binary=binary, host=host)
    if r.returncode != 0:
        raise TransientError(f"{host}: hddsim bench-case {' '.join(args)}: exit status {r.returncode}: {r.stderr.strip()}")
    return dict(ok=True, row=r.stdout.strip(), binary=binary, host=host)


def execute_batch(hddsim, batch, timeout_s=None):
    """Several tasks in one hddsim process (bench-case --batch: one case per stdin line, one answer
    per line): a list of execute()'s results, in order. The process start (most of a short run's
    cost, docs/campaigns.md) is paid once. A crash or a wrong answer count fails the whole batch
    (TransientError: retried as a whole)."""
    if len(batch) == 1 or any(any(c.isspace() for c in a) for args in batch for a in args):
        return [execute(hddsim, args, timeout_s) for args in batch]
    host = f"{socket.gethostname()}:{os.getpid()}"
    try:
        binary = binary_hash(hddsim)
    except OSError as e:
        return [dict(ok=False, error=f"{host}: hddsim {hddsim}: {e.strerror}", binary="", host=host)] * len(batch)
    stdin = "".join(" ".join(["--run-hash"] + list(args)) + "\n" for args in batch)
    try:
        r = subprocess.run([hddsim, "bench-case", "--batch"], input=stdin, capture_output=True, text=True,
                           timeout=None if timeout_s is None else timeout_s * len(batch))
    except subprocess.TimeoutExpired:
        raise TransientError(f"{host}: hddsim bench-case --batch of {len(batch)}: no result within {timeout_s} s per task")
    answers = r.stdout.splitlines()
    if r.returncode != 0 or len(answers) != len(batch):
        raise TransientError(f"{host}: hddsim bench-case --batch of {len(batch)}: exit status {r.returncode}, "
                             f"{len(answers)} answers: {r.stderr.strip()[:200]}")
    out = []
    for a in answers:
        if a.startswith("ok "):
            out.append(dict(ok=True, row=a[3:], binary=binary, host=host))
        else:
            out.append(dict(ok=False, error=f"hddsim bench-case refused: {a.removeprefix('error ')}", binary=binary,
                            host=host))
    return out


def batch_size(todo, workers, requested):
    """Tasks per process: as asked, or (0) about 1 simulated second per batch, at most 25, and at
    least 4 batches per worker so that the workers stay evenly loaded."""
    if requested:
        return requested
    if not todo:
        return 1
    mean = sum(t["duration_s"] for t in todo) / len(todo)
    k = max(1, min(25, round(1.0 / mean) if mean > 0 else 25))
    return max(1, min(k, len(todo) // (4 * max(1, workers))))


def bench_args(controller, scenario, drive, seed, population_seed, population_size, duration_s, window_s, overrides=()):
    """The bench-case arguments of one task; overrides: NAME=VALUE strings (user units)."""
    args = ["--controller", controller, "--scenario", scenario, "--drive", str(drive), "--seed", str(seed),
            "--population-seed", str(population_seed), "--population-size", str(population_size),
            "--duration-s", repr(float(duration_s)), "--window-s", repr(float(window_s))]
    for o in overrides:
        args += ["--set", o]
    return args


def fingerprint(args):
    """What a journal line is valid for: the task's exact arguments."""
    return hashlib.sha1("\0".join(args).encode()).hexdigest()[:16]


def metrics_header(hddsim):
    return subprocess.run([hddsim, "bench-case", "--header", "--run-hash", "--scenario", "track", "--duration-s", "0.001",
                           "--window-s", "0.001"], check=True, capture_output=True, text=True).stdout.splitlines()[0]


def fmt_s(s):
    return f"{s / 60:.1f} min" if s >= 120 else f"{s:.0f} s"


def read_journal(path, header, n_fields):
    """task id -> (fingerprint, row) of the finished tasks; None when the journal belongs to another
    binary or metric set."""
    with open(path) as f:
        lines = f.readlines()
    if not lines or lines[0] != header:
        return None
    done = {}
    for line in lines[1:]:
        if not line.endswith("\n"):
            continue  # cut by an interruption
        parts = line.rstrip("\n").split(" ", 2)
        if len(parts) == 3 and len(parts[2].split(",")) == n_fields:
            done[parts[0]] = (parts[1], parts[2])
    return done


class Results:
    def __init__(self, header, rows, failed, interrupted, wall_s, run_now, hosts):
        self.header = header        # the metrics columns (comma-separated, run_hash last)
        self.rows = rows            # task id -> metrics row
        self.failed = failed        # task id -> error, after the retries
        self.interrupted = interrupted
        self.wall_s = wall_s
        self.run_now = run_now      # tasks run by this invocation
        self.hosts = hosts          # worker (host:pid) -> tasks it ran now


def run_tasks(hddsim, tasks, out, jobs=None, scheduler=None, worker_hddsim=None, retries=2, timeout_s=None,
              stop_after=0, fresh=False, tag="campaign", batch=0):
    """Runs the tasks not in the journal; see the module's doc. hddsim: the local binary (its hash
    keys the journal, it gives the metrics header)."""
    ids = [t["task_id"] for t in tasks]
    if len(set(ids)) != len(ids):
        dup = sorted({i for i in ids if ids.count(i) > 1})
        raise SystemExit(f"{tag}: task ids not unique: {', '.join(dup[:5])}")
    header = metrics_header(hddsim)
    n_fields = len(header.split(","))
    binary = binary_hash(hddsim)
    journal_path = os.path.join(out, JOURNAL)
    journal_header = f"# hddsim {binary} | {header}\n"
    done = {}
    if os.path.exists(journal_path) and not fresh:
        found = read_journal(journal_path, journal_header, n_fields)
        if found is None:
            raise SystemExit(f"{tag}: {journal_path} comes from another hddsim or metric set; rerun with --fresh "
                             "(or another --out) to start over")
        for t in tasks:
            if t["task_id"] in found and found[t["task_id"]][0] == fingerprint(t["args"]):
                done[t["task_id"]] = found[t["task_id"]][1]
    else:
        os.makedirs(out, exist_ok=True)
        with open(journal_path, "w") as f:
            f.write(journal_header)
    todo = [t for t in tasks if t["task_id"] not in done]
    where = f"the Dask cluster at {scheduler}" if scheduler else f"{jobs} local worker(s)"
    log(f"{tag}: {len(tasks)} tasks, {len(done)} already done, {len(todo)} to run on {where}")
    failed, hosts = {}, {}
    t0 = time.monotonic()
    simulated = sum(t["duration_s"] for t in todo)
    state = dict(finished=0, sim=0.0, last_print=0.0)

    with open(journal_path, "a") as journal:
        def finish(t, result, error=None):
            """One task's final outcome; True to stop (stop_after reached)."""
            if error is None and result["binary"] != binary:
                error = (f"{result['host']} ran hddsim {result['binary'][:12]}, not this one ({binary[:12]}): install the "
                         "same build on every worker")
            elif error is None and not result["ok"]:
                error = result["error"]
            if error is None:
                row = result["row"]
                if len(row.split(",")) != n_fields:
                    error = f"hddsim answered {len(row.split(','))} fields, not {n_fields}: {row[:80]}"
            if error is not None:
                failed[t["task_id"]] = error
                log(f"{tag}: task {t['task_id']} FAILED: {error}")
            else:
                journal.write(f"{t['task_id']} {fingerprint(t['args'])} {row}\n")
                journal.flush()
                done[t["task_id"]] = row
                hosts[result["host"]] = hosts.get(result["host"], 0) + 1
            state["finished"] += 1
            state["sim"] += t["duration_s"]
            now = time.monotonic()
            if now - state["last_print"] > 2 or state["finished"] == len(todo):
                state["last_print"] = now
                elapsed = now - t0
                eta = elapsed * (simulated - state["sim"]) / state["sim"] if state["sim"] > 0 else 0
                log(f"  [{state['finished']:5d}/{len(todo)}] {100 * state['finished'] / max(1, len(todo)):5.1f} %  "
                    f"elapsed {fmt_s(elapsed)}, ETA {fmt_s(eta)}  ({t['task_id']})")
            return bool(stop_after) and state["finished"] >= stop_after

        run = _run_dask if scheduler else _run_local
        interrupted = run(todo, finish, hddsim=worker_hddsim or hddsim, jobs=jobs, scheduler=scheduler, retries=retries,
                          timeout_s=timeout_s, batch=batch)
    wall = time.monotonic() - t0
    if interrupted:
        log(f"{tag}: stopped after {state['finished']} task(s); rerun to resume ({len(tasks) - len(done)} left)")
    return Results(header, done, failed, interrupted, wall, len(todo), hosts)


def _run_local(todo, finish, hddsim, jobs, retries, timeout_s, batch, **_):
    """A pool of worker processes, each running one hddsim at a time (a batch of tasks each); a
    transient failure is resubmitted (a broken pool replaced) up to `retries` times."""
    k = batch_size(todo, jobs, batch)
    groups = [todo[i:i + k] for i in range(0, len(todo), k)]
    attempts = {}
    pending = {}
    pool = concurrent.futures.ProcessPoolExecutor(max_workers=jobs)

    def submit(g):
        pending[pool.submit(execute_batch, hddsim, [t["args"] for t in g], timeout_s)] = g

    try:
        for g in groups:
            submit(g)
        while pending:
            fut = next(concurrent.futures.as_completed(pending))
            g = pending.pop(fut)
            try:
                results = fut.result()
            except (TransientError, concurrent.futures.process.BrokenProcessPool, OSError) as e:
                key = g[0]["task_id"]
                attempts[key] = attempts.get(key, 0) + 1
                if attempts[key] <= retries:
                    log(f"campaign: {len(g)} task(s) from {key} on: attempt {attempts[key]} failed ({e}); retrying")
                    if isinstance(e, concurrent.futures.process.BrokenProcessPool):
                        # Every pending future of a broken pool fails: move them all to a new pool.
                        pool.shutdown(wait=False, cancel_futures=True)
                        pool = concurrent.futures.ProcessPoolExecutor(max_workers=jobs)
                        moved = list(pending.values()) + [g]
                        pending.clear()
                        for x in moved:
                            submit(x)
                    else:
                        submit(g)
                    continue
                results = [None] * len(g)
                error = f"{e} (after {retries} retries)"
            for t, result in zip(g, results):
                if finish(t, result, error=None if result is not None else error):
                    return True
        return False
    except KeyboardInterrupt:
        return True
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _run_dask(todo, finish, hddsim, scheduler, retries, timeout_s, batch, **_):
    """Every task a future on the cluster (retries=; the scheduler reruns a lost worker's tasks);
    results gathered as they complete."""
    try:
        import cloudpickle
        import distributed
    except ImportError:
        raise SystemExit("campaign: --scheduler needs Dask distributed (Debian: apt-get install python3-distributed)")
    # The workers need not have this module: execute() and its helpers travel by value.
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    client = distributed.Client(scheduler, timeout="30s")
    try:
        run_id = uuid.uuid4().hex[:8]  # unique keys: never a cached result of an earlier run
        k = batch_size(todo, sum(client.nthreads().values()), batch)
        futures = {}
        for i in range(0, len(todo), k):
            g = todo[i:i + k]
            fut = client.submit(execute_batch, hddsim, [t["args"] for t in g], timeout_s,
                                key=f"hddsim-bench-case-{run_id}-{i}", retries=retries, pure=False)
            futures[fut] = g
        try:
            for fut in distributed.as_completed(list(futures)):
                g = futures[fut]
                if fut.status == "finished":
                    results, error = fut.result(), None
                else:
                    exc = fut.exception()
                    results, error = [None] * len(g), f"{type(exc).__name__}: {exc} (after {retries} retries)"
                for t, result in zip(g, results):
                    if finish(t, result, error=error):
                        return True
            return False
        except KeyboardInterrupt:
            return True
        finally:
            client.cancel(list(futures))
    finally:
        client.close()
