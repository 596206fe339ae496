#!/usr/bin/python3
"""scripts/campaign on a real Dask cluster on this machine (issue 18): a dask-scheduler and two
dask-worker processes on a local port, no mocks.

    dask_cluster_test.py REPO_ROOT HDDSIM WORK_DIR cluster   # the cluster checks below
    dask_cluster_test.py REPO_ROOT HDDSIM WORK_DIR file      # campaign-file errors (no cluster)

cluster: a 12-task campaign run locally (a process per task) and on the cluster (4 tasks per
process) gives the same results.csv bytes (and the same run_hash per task; both workers ran tasks;
seeds and drives differ in their hashes); a
campaign with a parameter the engine refuses exits 5, names the failed tasks, keeps their error
in their rows and completes the others (in the same batches as the refused ones); a run stopped after 5 tasks and resumed on the cluster
runs only the other 7 and gives the same bytes; a worker killed mid-run loses nothing (the
scheduler reruns its tasks on the other worker) and the table is again the same.
"""
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time

root, hddsim, work, mode = sys.argv[1:5]
campaign_script = os.path.join(root, "scripts", "campaign")
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)

CAMPAIGN = """
name = "dask-test"
controllers = ["pid", "nn"]
scenarios = ["track", "step0.5", "sine200"]
drives = [0, 3]
seeds = [2]
duration_s = 0.2
window_s = 0.1
population_size = 5
"""


def fail(msg):
    print(f"FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def write(name, text):
    path = os.path.join(work, name)
    with open(path, "w") as f:
        f.write(text)
    return path


def campaign(*args, wait=True):
    cmd = ["/usr/bin/python3", campaign_script, "--hddsim", hddsim] + list(args)
    if not wait:
        return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    r = subprocess.run(cmd, capture_output=True, text=True)
    return r.returncode, r.stdout, r.stderr


def read_table(out):
    with open(os.path.join(out, "results.csv")) as f:
        return list(csv.DictReader(f))


def read_bytes(out):
    with open(os.path.join(out, "results.csv"), "rb") as f:
        return f.read()


def run_info(out):
    with open(os.path.join(out, "run_info.json")) as f:
        return json.load(f)


def file_errors():
    """Bad campaign files: exit 2, the message names the field."""
    base = dict(controllers='["pid"]', scenarios='["track"]', seeds="[1]", duration_s="0.2", window_s="0.1")
    cases = [
        (dict(controllers='["pidd"]'), "controllers: 'pidd' is not one of"),
        (dict(scenarios='["trak"]'), "scenarios: 'trak' is not one of"),
        (dict(seeds="[1, -2]"), "seeds: -2 is not an integer >= 0"),
        (dict(seeds='{ first = 5, last = 2 }'), "seeds: first and last must be integers, first <= last"),
        (dict(window_s="0.5"), "window_s: 0.5 must be > 0 and at most duration_s"),
        (dict(duration_s='"long"'), "duration_s: 'long' is not a number"),
        (dict(drives="[0, 101]"), "drives: drive 101 is beyond population_size (100)"),
        (dict(sedes="[1]"), "unknown field sedes"),
        (dict(seeds=None), "seeds: missing"),
        (dict(parameter_sets='[{ name = "a b", set = {} }]'), "parameter_sets[0].name"),
        (dict(parameter_sets='[{ name = "a", set = { pid_kp = "x" } }]'), "parameter_sets[0].set.pid_kp: 'x' is not a number"),
        (dict(parameter_sets='[{ name = "a" }, { name = "a" }]'), "parameter_sets: the name a is used twice"),
        (dict(parameter_sets='[{ name = "a", set = { "pid kp" = 1 } }]'), "the parameter name 'pid kp' has a space"),
    ]
    for i, (change, expected) in enumerate(cases):
        fields = dict(base, **change)
        text = "\n".join(f"{k} = {v}" for k, v in fields.items() if v is not None) + "\n"
        rc, _, err = campaign(write(f"bad{i}.toml", text), "--list")
        if rc != 2 or expected not in err:
            fail(f"campaign file {fields}: exit {rc}, stderr {err.strip()!r}; expected exit 2 and {expected!r}")
    rc, _, err = campaign(write("syntax.toml", "seeds = [1,\n"), "--list")
    if rc != 2 or "syntax" not in err:
        fail(f"a TOML syntax error: exit {rc}, {err.strip()!r}")
    # The same campaign as JSON and as TOML: the same task list; a grid expands per combination.
    grid = dict(controllers=["pid"], scenarios=["track"], seeds={"first": 1, "last": 3}, duration_s=0.2, window_s=0.1,
                parameter_sets=[{"name": "kp", "set": {"pid_kp": [0.02, 0.03], "pid_ki": 1.5}}])
    rc, out_json, err = campaign(write("grid.json", json.dumps(grid)), "--list")
    rc2, out_toml, _ = campaign(write("grid.toml", 'controllers = ["pid"]\nscenarios = ["track"]\nseeds = { first = 1, last = 3 }\n'
                                      'duration_s = 0.2\nwindow_s = 0.1\n[[parameter_sets]]\nname = "kp"\n'
                                      'set = { pid_kp = [0.02, 0.03], pid_ki = 1.5 }\n'), "--list")
    keys = out_json.split()
    if rc != 0 or rc2 != 0 or out_json != out_toml or len(keys) != 6 or "kp[pid_kp=0.03]/pid/track/d000/s3" not in keys:
        fail(f"grid campaign: exit {rc}/{rc2}, keys {keys}, {err.strip()}")
    print("campaign files: every bad field named, JSON = TOML, the grid expanded")


def start_cluster():
    for tool in ("dask-scheduler", "dask-worker"):
        if not shutil.which(tool):
            fail(f"{tool} not found: apt-get install python3-distributed (scripts/setup)")
    sched_file = os.path.join(work, "scheduler.json")
    logs = []
    procs = {}

    def start(name, cmd):
        log = open(os.path.join(work, f"{name}.log"), "w")
        logs.append(log)
        procs[name] = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, cwd=work)

    start("scheduler", ["dask-scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                        "--scheduler-file", sched_file])
    deadline = time.monotonic() + 60
    while not os.path.exists(sched_file):
        if procs["scheduler"].poll() is not None or time.monotonic() > deadline:
            fail("dask-scheduler did not start (scheduler.log)")
        time.sleep(0.1)
    for i in (1, 2):
        start(f"worker{i}", ["dask-worker", "--scheduler-file", sched_file, "--host", "127.0.0.1", "--nthreads", "1",
                             "--nworkers", "1", "--no-nanny", "--no-dashboard", "--name", f"worker{i}", "--death-timeout",
                             "60", "--local-directory", os.path.join(work, f"worker{i}")])
    with open(sched_file) as f:
        address = json.load(f)["address"]
    import distributed
    with distributed.Client(address, timeout="60s") as c:
        c.wait_for_workers(2, timeout=60)
    return address, procs, logs


def cluster():
    spec = write("campaign.toml", CAMPAIGN)
    # One process per task here; batches of 4 tasks per process on the cluster below.
    rc, _, err = campaign(spec, "--out", os.path.join(work, "local"), "--jobs", "2", "--batch", "1")
    if rc != 0:
        fail(f"local run: exit {rc}: {err}")
    local = read_bytes(os.path.join(work, "local"))
    rows = read_table(os.path.join(work, "local"))
    if len(rows) != 12 or any(r["status"] != "ok" for r in rows):
        fail(f"local run: {len(rows)} rows, statuses {[r['status'] for r in rows]}")
    hashes = [r["run_hash"] for r in rows]
    if len(set(hashes)) != 12:
        fail(f"local run: only {len(set(hashes))} distinct run hashes over 12 different tasks")

    address, procs, logs = start_cluster()
    try:
        # 1. The same table on the cluster, bit for bit, both workers used.
        out = os.path.join(work, "dask")
        rc, _, err = campaign(spec, "--out", out, "--scheduler", address, "--batch", "4")
        if rc != 0:
            fail(f"cluster run: exit {rc}: {err}")
        if read_bytes(out) != local:
            diff = [(a["task_key"], a["run_hash"], b["run_hash"]) for a, b in zip(rows, read_table(out)) if a != b]
            fail(f"cluster table differs from the local one: {diff[:3]}")
        per_worker = run_info(out)["tasks_per_worker"]
        if len(per_worker) != 2 or sum(per_worker.values()) != 12:
            fail(f"cluster run: tasks per worker {per_worker}, expected both workers, 12 tasks")

        # 2. A parameter the engine refuses: those tasks fail (named, exit 5), the others complete.
        bad = write("bad.toml", CAMPAIGN.replace('scenarios = ["track", "step0.5", "sine200"]', 'scenarios = ["track"]')
                    + '[[parameter_sets]]\nname = "default"\n[[parameter_sets]]\nname = "kp"\nset = { pid_kp = [0.03, 1e9] }\n')
        out = os.path.join(work, "bad")
        rc, _, err = campaign(bad, "--out", out, "--scheduler", address, "--retries", "1", "--batch", "3")
        table = read_table(out)
        failed = [r for r in table if r["status"] == "failed"]
        ok = [r for r in table if r["status"] == "ok"]
        if rc != 5 or len(table) != 12 or len(failed) != 4 or len(ok) != 8:
            fail(f"refused parameter: exit {rc}, {len(table)} rows, {len(failed)} failed, {len(ok)} ok: {err}")
        for r in failed:
            if "pid_kp=1000000000.0" not in r["task_key"] or "pid_kp" not in r["error"] or r["run_hash"]:
                fail(f"failed row {r['task_key']}: error {r['error']!r}, run_hash {r['run_hash']!r}")
            if r["task_key"] not in err:
                fail(f"the failed task {r['task_key']} is not named on stderr")
        by_key = {r["task_key"]: r for r in rows}
        for r in ok:
            if r["parameter_set"] == "default" and r["run_hash"] != by_key[r["task_key"]]["run_hash"]:
                fail(f"{r['task_key']}: run_hash {r['run_hash']} here, {by_key[r['task_key']]['run_hash']} locally")
            if r["run_hash"] == "" or r["error"]:
                fail(f"ok row {r['task_key']} without a run_hash or with an error")

        # 3. Resume: stopped after 5 tasks (locally), the other 7 on the cluster, the same bytes.
        out = os.path.join(work, "resume")
        rc, _, err = campaign(spec, "--out", out, "--jobs", "1", "--stop-after", "5")
        if rc != 3 or os.path.exists(os.path.join(out, "results.csv")):
            fail(f"a stopped run: exit {rc} (expected 3), results.csv written: {err}")
        rc, _, err = campaign(spec, "--out", out, "--scheduler", address)
        if rc != 0 or "12 tasks, 5 already done, 7 to run" not in err or run_info(out)["run_now"] != 7:
            fail(f"resume: exit {rc}: {err}")
        if read_bytes(out) != local:
            fail("the resumed table differs from a straight run")
        rc, _, err = campaign(spec, "--out", out, "--scheduler", address)
        if rc != 0 or "0 to run" not in err or read_bytes(out) != local:
            fail(f"rerun of a finished campaign: exit {rc}: {err}")

        # 4. A worker killed while the campaign runs: its tasks rerun on the other one.
        out = os.path.join(work, "lost")
        p = campaign(spec, "--out", out, "--scheduler", address, wait=False)
        journal = os.path.join(out, "results.journal")
        lines_at_kill = None
        deadline = time.monotonic() + 120
        while p.poll() is None and time.monotonic() < deadline:
            if os.path.exists(journal):
                with open(journal) as f:
                    n = sum(1 for _ in f) - 1
                if n >= 1:
                    procs["worker2"].send_signal(signal.SIGKILL)
                    lines_at_kill = n
                    break
            time.sleep(0.02)
        _, err = p.communicate(timeout=120)
        if lines_at_kill is None or lines_at_kill >= 12:
            fail(f"worker 2 was not killed during the run (journal lines {lines_at_kill})")
        if p.returncode != 0 or read_bytes(out) != local:
            fail(f"after a worker was lost: exit {p.returncode}, table equal {read_bytes(out) == local}: {err}")
        print(f"dask cluster: 12 tasks bit for bit as the local run ({per_worker}); refused parameter reported; "
              f"resumed 7 of 12; worker killed after {lines_at_kill} task(s), nothing lost")
    finally:
        for name, proc in procs.items():
            if proc.poll() is None:
                proc.terminate()
        for proc in procs.values():
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
        for log in logs:
            log.close()


if mode == "file":
    file_errors()
elif mode == "cluster":
    cluster()
else:
    fail(f"mode {mode}: cluster or file")
