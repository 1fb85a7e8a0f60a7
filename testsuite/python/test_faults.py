"""Real faults: a writer killed with SIGKILL, and a disk that fills up.

Each case runs a writer in a subprocess and injects the fault from outside:
- SIGKILL while a checkpoint is being saved, early (the temporary file has
  just been created), in the middle (half of the final size written) and
  late (90%): the previous checkpoint keeps its bytes, loads, and continues
  exactly as the run that was never interrupted; the next save removes the
  temporary file the killed writer left;
- SIGKILL while a trajectory is being written, at several times: the file
  reads back up to its last complete frame, every frame equal bit for bit
  to the uninterrupted run; a restart from the run's checkpoint appends to it
  and the result equals the uninterrupted trajectory;
- a file size limit (RLIMIT_FSIZE, the writer's view of a full disk): the
  save and the frame fail with an error naming the file, the old checkpoint
  is untouched and no temporary file is left.
The simulations are deterministic (no thermal noise), so "the same run" is
a bitwise comparison.
"""

import os
import pathlib
import select
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from cellflow import checkpoint
from cellflow.io import H5mdTrajectory, read_trajectory

# The scenario, imported by the writer subprocess and by this test.
SCENARIO = textwrap.dedent('''
    import numpy as np
    import cellflow

    def fluid_system(n=56):
        """A periodic fluid with a body force and coupled particles: a checkpoint
        of about 45 MB, so that a save takes long enough to be hit."""
        s = cellflow.System(box_l=[n, n, n], time_step=1.0)
        lbf = cellflow.lb.LBFluid(agrid=1.0, tau=1.0, density=1.0, kinematic_viscosity=1 / 6,
                                  ext_force_density=[1e-5, 0, 0])
        s.lb = lbf
        rng = np.random.default_rng(3)
        s.part.add(pos=rng.random((200, 3)) * n, mass=np.full(200, 2.0))
        s.thermostat.set_lb(LB_fluid=lbf, gamma=0.5)
        return s

    def particle_system(n=10000):
        """Many free particles with a constant force: large frames, cheap steps,
        so that a kill most likely lands inside a frame's write."""
        s = cellflow.System(box_l=[40.0, 40.0, 40.0], time_step=0.01)
        rng = np.random.default_rng(4)
        s.part.add(pos=rng.random((n, 3)) * 40, v=rng.normal(size=(n, 3)))
        s.part.all().ext_force = np.tile([0.0, 0.0, -0.1], (n, 1))
        return s
''')

CHECKPOINT_WRITER = textwrap.dedent('''
    import sys
    from cellflow import checkpoint
    import scenario
    s = scenario.fluid_system()
    s.integrator.run(5)
    checkpoint.save(s, "run.chk")
    print("saved", flush=True)
    while True:  # the saves the test kills
        s.integrator.run(1)
        print("saving", flush=True)
        checkpoint.save(s, "run.chk")
''')

TRAJECTORY_WRITER = textwrap.dedent('''
    from cellflow import checkpoint
    from cellflow.io import H5mdTrajectory
    import scenario
    s = scenario.particle_system()
    traj = H5mdTrajectory(s, "traj.h5", every=1)
    s.integrator.run(10)
    checkpoint.save(s, "run.chk")
    print("checkpointed", flush=True)
    s.integrator.run(10 ** 6)
''')


@pytest.fixture()
def workdir(tmp_path, monkeypatch):
    (tmp_path / "scenario.py").write_text(SCENARIO)
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def start(workdir, source):
    script = workdir / "writer.py"
    script.write_text(source)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(workdir), env.get("PYTHONPATH")) if p)
    return subprocess.Popen([sys.executable, str(script)], cwd=workdir, env=env,
                            stdout=subprocess.PIPE, text=True)


def wait_for(process, line, timeout=120):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        ready, _, _ = select.select([process.stdout], [], [], deadline - time.monotonic())
        if not ready:
            break
        got = process.stdout.readline()
        if got.strip() == line:
            return
        if got == "" and process.poll() is not None:
            break
    process.kill()
    raise AssertionError(f"the writer did not print {line!r} (exit code {process.poll()})")


def kill(process):
    process.send_signal(signal.SIGKILL)
    process.wait()


def temporaries(folder):
    return sorted(p.name for p in pathlib.Path(folder).glob("*.tmp"))


def full_state(system):
    parts = system.part.all()
    state = [parts.pos, parts.v, parts.f, np.array([system.time])]
    if system.lb is not None:
        state.append(system.lb._core.raw_state()[0])
    return state


@pytest.mark.parametrize("point", [0.0, 0.5, 0.9], ids=["early", "middle", "late"])
def test_kill_during_checkpoint_save(workdir, point):
    import scenario
    writer = start(workdir, CHECKPOINT_WRITER)
    wait_for(writer, "saved")
    size = os.path.getsize("run.chk")
    hit = None
    for _ in range(20):  # a save that ends before the kill point: aim at the next one
        wait_for(writer, "saving")
        seen = False
        deadline = time.monotonic() + 60
        while hit is None:
            assert writer.poll() is None, f"the writer died (exit code {writer.poll()})"
            assert time.monotonic() < deadline, "a save took more than 60 s"
            temps = list(workdir.glob("run.chk.*.tmp"))
            if not temps:
                if seen:
                    break  # that save completed
                time.sleep(1e-4)  # leave the writer its core
                continue
            seen = True
            try:
                if temps[0].stat().st_size >= point * size:
                    kill(writer)
                    hit = temps[0].name
            except FileNotFoundError:  # renamed into place meanwhile
                pass
        if hit is not None:
            break
    assert hit is not None, "no save was hit"
    assert hit in temporaries(workdir)  # what the killed writer left
    # the checkpoint is the last completed save: it loads and continues as
    # the uninterrupted run, bit for bit
    restarted = checkpoint.load("run.chk")
    steps = round(restarted.time / restarted.time_step)
    assert steps >= 5
    restarted.integrator.run(7)
    reference = scenario.fluid_system()
    reference.integrator.run(steps + 7)
    for x, y in zip(full_state(restarted), full_state(reference)):
        assert np.array_equal(x, y)
    # the next save removes what the killed one left (its process is gone)
    checkpoint.save(restarted, "run.chk")
    assert temporaries(workdir) == []


@pytest.mark.parametrize("delay", [0.02, 0.1, 0.3])
def test_kill_during_trajectory_writing(workdir, delay):
    import scenario
    writer = start(workdir, TRAJECTORY_WRITER)
    wait_for(writer, "checkpointed")
    time.sleep(delay)
    kill(writer)
    frames = read_trajectory("traj.h5")
    complete = len(frames["step"])
    assert complete >= 11  # the frames before the checkpoint were flushed
    # the uninterrupted run, frame by frame
    reference = scenario.particle_system()
    for k in range(complete):
        assert frames["step"][k] == k
        assert np.array_equal(frames["position"][k], reference.part.all().pos)
        assert np.array_equal(frames["velocity"][k], reference.part.all().v)
        reference.integrator.run(1)
    # restart from the checkpoint (step 10) and append: frames from step 10
    # on are replaced by the continued run
    restarted = checkpoint.load("run.chk")
    traj = H5mdTrajectory(restarted, "traj.h5", every=1, mode="a")
    restarted.integrator.run(complete + 4 - round(restarted.time / restarted.time_step))
    traj.close()
    appended = read_trajectory("traj.h5")
    assert list(appended["step"]) == list(range(complete + 5))
    reference = scenario.particle_system()
    reference.integrator.run(complete + 4)
    assert np.array_equal(appended["position"][-1], reference.part.all().pos)
    assert np.array_equal(appended["force"][-1], reference.part.all().f)


FULL_DISK_WRITER = textwrap.dedent('''
    import resource, signal, sys
    from cellflow import checkpoint
    from cellflow.io import H5mdTrajectory
    import scenario
    s = scenario.fluid_system(24)
    checkpoint.save(s, "run.chk")
    traj = H5mdTrajectory(s, "traj.h5", every=1000)
    limit = int(sys.argv[1])
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    s.integrator.run(3)
    try:
        checkpoint.save(s, "run.chk")
        print("checkpoint: saved")
    except Exception as e:
        print(f"checkpoint: {type(e).__name__}: {e}")
    try:
        for _ in range(200):
            traj.write()
        print("trajectory: written")
    except Exception as e:
        print(f"trajectory: {type(e).__name__}: {e}")
''')


def test_full_disk(workdir):
    script = workdir / "writer.py"
    script.write_text(FULL_DISK_WRITER)
    env = dict(os.environ, OMP_NUM_THREADS="1",
               PYTHONPATH=os.pathsep.join(p for p in (str(workdir), os.environ.get("PYTHONPATH"))
                                          if p))
    # the first checkpoint (made before the limit) is ~3.3 MB: the second cannot fit
    out = subprocess.run([sys.executable, str(script), str(1_000_000)], cwd=workdir, env=env,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    lines = dict(line.split(": ", 1) for line in out.stdout.splitlines())
    assert lines["checkpoint"].startswith(("CheckpointError", "OSError")), lines["checkpoint"]
    assert "run.chk" in lines["checkpoint"]
    assert lines["trajectory"].startswith("OSError"), lines["trajectory"]
    assert "traj.h5" in lines["trajectory"]
    assert temporaries(workdir) == []
    checkpoint.load("run.chk")  # the old checkpoint is intact
    assert len(read_trajectory("traj.h5")["step"]) >= 1
