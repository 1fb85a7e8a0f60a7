"""Fuzzing the readers: damaged mesh files, checkpoints and trajectories.

Seeded, with a fixed number of cases per reader. Each case is a valid file with one kind of
damage: bytes flipped or overwritten, the file cut short, lines dropped or
repeated, fields replaced by huge counts, NaN, inf or words. Loading it must
either succeed (the damage hit something unused, or a value that is still
valid) or raise the reader's documented error, which names the file:
``MeshError`` (mesh), ``CheckpointError`` (checkpoint), ``TrajectoryError``
(reading a trajectory) and ``ValueError``/``RuntimeError`` from the appender.
Never a crash, a hang, a ``MemoryError`` from a count in the file, or a
different exception. A mutated checkpoint that loads must hold exactly the
saved state (its datasets carry Fletcher-32 checksums), so damage cannot
give a silently wrong state.

Each reader runs in a subprocess with a time limit, so that a crash or a
hang is reported with the seed and the case instead of killing the test run.
``CELLFLOW_FUZZ_SCALE`` multiplies the numbers of cases (e.g. 20 for a long run).
"""

import os
import subprocess
import sys
import textwrap

import pytest

# a fixed number of cases per reader (the same cases on any machine), and a
# time limit that only catches a hang; CELLFLOW_FUZZ_SCALE multiplies the counts
SCALE = float(os.environ.get("CELLFLOW_FUZZ_SCALE", "1"))
CASES = {"mesh": 5000, "checkpoint": 5000, "trajectory": 8000}  # (8000: about 30 s)
SECONDS = 300.0

COMMON = textwrap.dedent('''
    import os, sys, time, traceback
    import numpy as np
    SEED, CASES, SECONDS = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
    rng = np.random.default_rng(SEED)
    WORDS = [b"nan", b"inf", b"-inf", b"1e308", b"-1e308", b"99999999999999999999", b"x",
             b"-1", b"0", b"", b"1e-320", b"3.5", b"\\xff\\xfe", b"2147483648"]

    def mutate_bytes(data):
        data = bytearray(data)
        kind = rng.integers(4)
        if kind == 0:  # flip bits
            for _ in range(rng.integers(1, 8)):
                i = rng.integers(len(data))
                data[i] ^= 1 << int(rng.integers(8))
        elif kind == 1:  # cut short
            data = data[: rng.integers(len(data))]
        elif kind == 2:  # overwrite a run with random bytes
            i = rng.integers(len(data))
            n = int(rng.integers(1, 64))
            data[i:i + n] = rng.integers(0, 256, size=min(n, len(data) - i), dtype=np.uint8).tobytes()
        else:  # write a large 64-bit count at a random 8-byte-aligned offset
            i = int(rng.integers(len(data) // 8)) * 8
            data[i:i + 8] = [2**31, 2**40, 2**62, 2**64 - 1][rng.integers(4)].to_bytes(8, "little")
        return bytes(data)

    def mutate_text(data):
        lines = data.split(b"\\n")
        kind = rng.integers(4)
        i = rng.integers(len(lines))
        if kind == 0:  # replace a field
            fields = lines[i].split()
            if fields:
                fields[rng.integers(len(fields))] = WORDS[rng.integers(len(WORDS))]
            lines[i] = b" ".join(fields)
        elif kind == 1:
            del lines[i]
        elif kind == 2:
            lines.insert(i, lines[rng.integers(len(lines))])
        else:
            return mutate_bytes(data)
        return b"\\n".join(lines)

    def fuzz(make_case, check, allowed):
        deadline = time.monotonic() + SECONDS
        counts = {"loaded": 0, "refused": 0}
        case = 0
        while case < CASES:
            if time.monotonic() > deadline:
                sys.exit(f"only {case} of {CASES} cases within {SECONDS} s")
            case += 1
            make_case()
            try:
                check()
                counts["loaded"] += 1
            except allowed as e:
                if not str(e):
                    sys.exit(f"case {case}: {type(e).__name__} without a message")
                counts["refused"] += 1
            except BaseException:
                print(f"case {case} (seed {SEED}) raised an undocumented error:", flush=True)
                traceback.print_exc()
                sys.exit(1)
        print(f"cases {case}: {counts}", flush=True)
''')

MESH = textwrap.dedent('''
    from cellflow.oif import meshes
    from cellflow.oif.mesh_io import MeshError, read_mesh, validate_mesh
    nodes, triangles = meshes.sphere(42, 3.0)
    good_n = "".join(f"{x!r} {y!r} {z!r}\\n" for x, y, z in nodes).encode()
    good_t = "".join(f"{a} {b} {c}\\n" for a, b, c in triangles).encode()

    def make_case():
        which = rng.integers(2)
        with open("n.dat", "wb") as f:
            f.write(mutate_text(good_n) if which == 0 else good_n)
        with open("t.dat", "wb") as f:
            f.write(mutate_text(good_t) if which == 1 else good_t)

    def check():  # what OifCellType(nodes_file=, triangles_file=) does
        n, t, n_lines, t_lines = read_mesh("n.dat", "t.dat")
        t, _ = validate_mesh(n, t, True, ("n.dat", "t.dat", n_lines, t_lines))
        assert np.all(np.isfinite(n)) and t.min() >= 0 and t.max() < len(n)

    fuzz(make_case, check, MeshError)
''')

CHECKPOINT = textwrap.dedent('''
    import cellflow
    from cellflow import checkpoint
    s = cellflow.System(box_l=[6.0, 6.0, 6.0], time_step=0.1)
    lbf = cellflow.lb.LBFluid(agrid=1.0, tau=0.1, density=1.0, kinematic_viscosity=1.0)
    s.lb = lbf
    s.part.add(pos=[[1.0, 2.0, 3.0], [3.0, 3.0, 3.0]], v=[[0.01, 0, 0], [0, 0.02, 0]])
    s.thermostat.set_lb(LB_fluid=lbf, gamma=1.0)
    s.integrator.run(3)
    checkpoint.save(s, "good.chk")
    good = open("good.chk", "rb").read()
    ref = checkpoint.load("good.chk")
    ref_state = (ref.part.all().pos, ref.part.all().v, ref.lb._core.raw_state()[0])

    def make_case():
        with open("case.chk", "wb") as f:
            f.write(mutate_bytes(good))

    def check():
        t = checkpoint.load("case.chk")
        state = (t.part.all().pos, t.part.all().v, t.lb._core.raw_state()[0])
        for a, b in zip(state, ref_state):  # loaded means: the saved state, exactly
            assert a.shape == b.shape and np.array_equal(a, b), "a damaged checkpoint loaded"

    fuzz(make_case, check, checkpoint.CheckpointError)
''')

TRAJECTORY = textwrap.dedent('''
    import cellflow
    from cellflow.io import ELEMENTS, H5mdTrajectory, TrajectoryError, read_trajectory
    def system():  # (its own generator: the cases must not depend on which were refused)
        s = cellflow.System(box_l=[5.0, 5.0, 5.0], time_step=0.1)
        s.part.add(pos=np.random.default_rng(0).random((20, 3)) * 5)
        return s
    s = system()
    t = H5mdTrajectory(s, "good.h5", every=1, mode="w")
    s.integrator.run(5)
    t.close()
    good = open("good.h5", "rb").read()
    reference = read_trajectory("good.h5")

    def make_case():
        with open("case.h5", "wb") as f:
            f.write(mutate_bytes(good))

    def check():
        frames = read_trajectory("case.h5")
        n = len(frames["step"])  # read means: the written frames (maybe fewer), exactly
        for key, value in frames.items():
            expected = reference[key][:n] if key in ("step", "time", *ELEMENTS) else reference[key]
            assert np.array_equal(value, expected), f"a damaged trajectory read ({key})"
        a = system()  # a system of the same box and particle number appends
        H5mdTrajectory(a, "case.h5", every=1, mode="a").close()

    fuzz(make_case, check, (TrajectoryError, ValueError, RuntimeError, OSError))
''')


@pytest.mark.parametrize("reader", ["mesh", "checkpoint", "trajectory"])
def test_fuzz(reader, tmp_path):
    source = COMMON + {"mesh": MESH, "checkpoint": CHECKPOINT, "trajectory": TRAJECTORY}[reader]
    script = tmp_path / "fuzz.py"
    script.write_text(source)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    try:
        out = subprocess.run([sys.executable, str(script), "2026", str(int(SCALE * CASES[reader])),
                              str(SECONDS)], cwd=tmp_path,
                             env=env, capture_output=True, text=True, timeout=SECONDS + 120)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{reader}: a case hung (no result within {SECONDS + 120} s)")
    assert out.returncode == 0, (f"{reader}: exit code {out.returncode} (a negative code is a "
                                 f"signal: {-out.returncode})\n{out.stdout}\n{out.stderr[-3000:]}")
    print(out.stdout)
