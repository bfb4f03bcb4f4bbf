"""A new user's tour of odd inputs across every command, counted by verdict.

    PYTHONPATH=. python scripts/tour_bad_inputs.py [--json FILE] [--only REGEX]

Each case runs ``adcs-mj`` in-process in a fresh folder holding a few fixtures (a
FIFO, a deep TOML, a huge file, ...), under a CPU-time and a wall-time alarm and an
address-space limit, and gets one verdict:

- ``clean``: a refusal with exit 2 and one error line naming what the case expects (or,
  for an input that is fine, exit 0), nothing left behind;
- ``misleading``: refused, but the line does not name what the user gave (or there are
  several lines);
- ``traceback``: an exception escaped, or a traceback reached stderr;
- ``silently accepted``: a bad input that ran and exited 0;
- ``unbounded``: the case hit the time (60 s of CPU, 300 s of wall) or memory limit;
- ``left files``: refused, but the folder changed.

The counts go to stdout (one line per verdict), the misfits with their message; the
exit status is 0 when every case is clean, else 1. The cases are the tour of issue 21
(none of them is a row of ``tests/test_bad_inputs.py``); ``tests/test_hardening.py``
keeps the ones fixed there as test rows. ``scripts/tour_bad_inputs_2.py`` is a second
tour on this harness (its own cases and fixtures, and Python API calls written
``py: CODE``); ``tests/test_hardening_messages.py`` keeps its fixes.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import io
import json
import os
import re
import resource
import shlex
import signal
import sys
import tempfile
from pathlib import Path

#: CPU seconds a case may use (the process's, all threads): unbounded work, however
#: loaded the machine is; and wall seconds, for a case that blocks (a FIFO) instead
TIME_LIMIT_S = 60
WALL_LIMIT_S = 300
MEMORY_LIMIT_BYTES = 8 << 30

OK = None  # the input is fine: exit 0 expected

#: (command line, regex the one error line must match -- or OK, or (status, regex))
CASES = [
    # -- analyze ---------------------------------------------------------------------
    ("analyze --config fifo.toml", r"--config = 'fifo\.toml'"),
    ("analyze --config /dev/zero", r"--config = '/dev/zero'"),
    ("analyze --config deep.toml", r"--config = 'deep\.toml'"),
    ("analyze --config deeparray.toml", r"--config = 'deeparray\.toml'"),
    ("analyze --config big.toml", r"--config = 'big\.toml'"),
    ("analyze --config " + "n" * 300 + ".toml", r"--config = 'n{300}\.toml'"),
    ("analyze --config .", r"--config = '\.'"),
    ("analyze --config ''", r"--config = ''"),
    ("analyze --config latin1.toml", r"--config = 'latin1\.toml' .*TOML"),
    ("analyze --config models/flexible_hda.toml", OK),
    ("analyze --config emptysec.toml", OK),
    ("analyze --config unknownsec.toml", r"nosuch"),
    ("analyze --config strmass.toml", r"hda\.mass_kg = '2\.5'"),
    ("analyze --config delaybig.toml", r"sensor\.delay_s = 1000000\.0"),
    ("analyze --json --quiet --config neg.toml", r"hda\.mass_kg = -1\.0"),
    # -- simulate --------------------------------------------------------------------
    ("simulate vibration --timestep 1e-12", r"--timestep = 1e-12"),
    ("simulate vibration --timestep 1e-15", r"--timestep = 1e-15"),
    ("simulate vibration --timestep 1", r"--timestep = 1\.0"),
    ("simulate vibration --sample-rate 1e12", r"--sample-rate = 1000000000000\.0"),
    ("simulate vibration --sample-rate 1", r"--sample-rate = 1\.0"),
    ("simulate vibration --duration 1e-9", r"--duration = 1e-09"),
    ("simulate vibration --duration 1e308", r"--duration = 1e\+308"),
    ("simulate vibration --freq 0", r"--freq = 0\.0"),
    ("simulate vibration --freq nan", r"--freq = nan"),
    ("simulate vibration --amp -0.5 --duration 0.01", OK),
    ("simulate vibration --amp nan", r"--amp = nan"),
    ("simulate vibration --gain -1", r"--gain = '-1'|--gain = -1"),
    ("simulate vibration --gain inf", r"--gain = 'inf'|--gain = inf"),
    ("simulate vibration --gain 1e9 --duration 0.01",
     (3, r"L = 1e\+09 is above the digital loop's stability limit")),
    ("simulate vibration --filter lp100", r"--filter"),
    ("simulate vibration --seed 1e3", r"--seed"),
    ("simulate vibration --seed 99999999999999999999999 --duration 0.01", OK),
    ("simulate vibration --out run.NPZ", r"--out = 'run\.NPZ'"),
    ("simulate vibration --out /dev/null", r"--out = '/dev/null'"),
    ("simulate vibration --out " + "o" * 300 + ".npz", r"--out = 'o{300}\.npz'"),
    ("simulate vibration --render /dev/full", r"--render = '/dev/full'"),
    ("simulate vibration --out fifo.npz", r"--out = 'fifo\.npz'"),
    ("simulate seek --tracks 50 --settle-tracks -1", r"--settle-tracks = -1\.0"),
    ("simulate seek --tracks 0.5", OK),
    ("simulate seek --tracks nan", r"--tracks = nan"),
    ("simulate seek --tracks 50 --settle-tracks 0", r"--settle-tracks = 0\.0"),
    ("simulate seek --vibration x,80", r"--vibration = 'x,80'"),
    ("simulate seek --vibration x,-80,0.5", r"--vibration = 'x,-80,0\.5'"),
    ("simulate shock --duration-ms 0", r"--duration-ms = 0\.0"),
    ("simulate shock --duration-ms nan", r"--duration-ms = nan"),
    ("simulate shock --snubbers maybe", r"--snubbers"),
    ("simulate random --duration 0.5 --psd 10:1e9", r"--psd = '10:1e9'"),
    ("simulate random --duration 0.5 --psd 10:0.01,5:0.02", r"--psd = '10:0\.01,5:0\.02'"),
    ("simulate random --duration 0.5 --psd 10:0.01", r"--psd = '10:0\.01'"),
    ("simulate random --duration 0.5 --psd abc", r"--psd = 'abc'"),
    ("simulate random --duration 0.5 --psd 10:-1,100:0.01", r"--psd = '10:-1,100:0\.01'"),
    ("simulate random --duration 0.5 --psd 10:0.01,1e9:0.01",
     r"--psd = '10:0\.01,(1e9|1000000000):0\.01' .*(Nyquist|rms)"),
    ("simulate random --duration 0.5 --profile nosuch", r"--profile"),
    ("simulate random --duration 0.5 --profile btx --psd 10:0.01,100:0.01", r"--psd"),
    ("simulate random --duration 1e9", r"--duration = 1000000000\.0"),
    ("simulate random --duration 0.5 --discard -1", r"--discard = -1\.0"),
    ("simulate impulse --at nan,0", r"--at = "),
    ("simulate impulse --at 0.05", r"--at = '0\.05'"),
    ("simulate impulse --contact-ms 1e9", r"--contact-ms = 1000000000\.0"),
    ("simulate impulse --axis z", r"--axis"),
    ("simulate windup --seek-ms 1e9", r"--seek-ms = 1000000000\.0"),
    ("simulate windup --seek-ms 0", r"--seek-ms = 0\.0"),
    ("simulate vibration --config strmass.toml", r"hda\.mass_kg = '2\.5'"),
    ("simulate vibration --adcs-path decoupled --gain adaptive --duration 0.01", OK),
    # -- validate --------------------------------------------------------------------
    ("validate --rack-drives 1", r"--rack-drives = 1"),
    ("validate --rack-drives -3", r"--rack-drives = -3"),
    ("validate --config fifo.toml", r"--config = 'fifo\.toml'"),
    ("validate --config deep.toml", r"--config = 'deep\.toml'"),
    # -- seek-stats ------------------------------------------------------------------
    ("seek-stats --lengths ''", r"--lengths = ''"),
    ("seek-stats --lengths 1e12", r"--lengths"),
    ("seek-stats --mix -5", r"--mix = -5"),
    ("seek-stats --max-tracks 0", r"--max-tracks = 0"),
    ("seek-stats --gain -1", r"--gain"),
    ("seek-stats --timestep 1e-12", r"--timestep = 1e-12"),
    ("seek-stats --lengths 10,20 --mix 3", r"--lengths|--mix"),
    # -- render ----------------------------------------------------------------------
    ("render windup --out v.mp4 --slowmo 1e6", r"--slowmo = 1000000\.0"),
    ("render windup --out v.mp4 --slowmo -1", r"--slowmo = -1\.0"),
    ("render windup --out v.mp4 --fps 1e6", r"--fps = 1000000\.0"),
    ("render windup --out v.mp4 --width 100000", r"--width = 100000"),
    ("render windup --out v.mp4 --height 3", r"--height = 3"),
    ("render windup --out v.mp4 --camera nosuch", r"--camera = 'nosuch'"),
    ("render windup --out v.mp4 --exaggerate -5", r"--exaggerate = -5\.0"),
    ("render windup --out v.mp4 --timestep 1e-12", r"--timestep = 1e-12"),
    ("render vibration --out v.mp4 --slowmo 1e5 --fps 240", r"--slowmo = 100000\.0"),
    ("render rack --out v.mp4 --slowmo 30000", r"--slowmo = 30000\.0"),
    ("render rack --out v.mp4 --drives 0", r"rack\.drives = 0|--drives = 0"),
    ("render nosuch --out v.mp4", r"nosuch"),
    ("render windup", r"--out"),
    ("render windup --out v.MP4 --config deep.toml", r"--config = 'deep\.toml'"),
    # -- reproduce, demo -------------------------------------------------------------
    ("reproduce --out rep --only ''", r"--only = ''"),
    ("reproduce --out rep --only 0", r"--only = '0'"),
    ("reproduce --out rep --only 1,1 --quick", OK),  # section 1 once: nothing to refuse
    ("reproduce --out rep --only a", r"--only = 'a'"),
    ("reproduce --out rep --config fifo.toml", r"--config = 'fifo\.toml'"),
    ("reproduce --out rep --seed -1", r"--seed = -1"),
    ("demo --out d --vib-filter lp999", r"--vib-filter"),
    ("demo --out d --tracks 0", r"--tracks = 0"),
    ("demo --out d --config deeparray.toml", r"--config = 'deeparray\.toml'"),
    ("demo --out d --seed -1", r"--seed = -1"),
    # -- bench -----------------------------------------------------------------------
    ("bench --worlds 1000000000", r"--worlds = 1000000000"),
    ("bench --threads 0", r"--threads = 0"),
    ("bench --batched-repeats 0", r"--batched-repeats = 0"),
    ("bench --duration nan", r"--duration = nan"),
    ("bench --config fifo.toml", r"--config = 'fifo\.toml'"),
    # -- sweep -----------------------------------------------------------------------
    ("sweep --scenario vibration --grid freq=10:100:1000000000 --out sw", r"--grid = "),
    ("sweep --scenario vibration --grid freq=10:100:1000 --grid amp=0.1:1:1000 "
     "--grid gain=0,opt --out sw", r"--grid = "),
    ("sweep --scenario vibration --mc 1000000000 --vary K_t=tol:0.03 --out sw",
     r"--mc = 1000000000"),
    ("sweep --study tolerances --mc 100000000 --out sw", r"--mc = 100000000"),
    ("sweep --scenario vibration --grid sensor.delay_s=0,100 --out sw", r"sensor\.delay_s"),
    ("sweep --scenario vibration --grid freq= --out sw", r"--grid = 'freq='"),
    ("sweep --scenario vibration --grid freq=10:100:1 --out sw", r"--grid = 'freq=10:100:1'"),
    ("sweep --scenario vibration --grid freq=40,40 --out sw", r"--grid = 'freq=40,40'"),
    ("sweep --scenario vibration --vary K_t=normal:1 --mc 5 --out sw", r"--vary"),
    ("sweep --scenario vibration --vary K_t=uniform:2:1 --mc 5 --out sw", r"--vary"),
    ("sweep --scenario vibration --set gain --out sw", r"--set = 'gain'"),
    ("sweep --scenario vibration --set simulation.timestep_s=1e-12 --out sw",
     r"timestep"),
    ("sweep --scenario vibration --grid freq=40,80 --grid freq=10,20 --out sw", r"freq"),
    ("sweep --scenario vibration --out ''", r"--out = ''"),
    ("sweep --scenario vibration --config deep.toml --out sw", r"--config = 'deep\.toml'"),
    ("sweep --scenario vibration --dask nonsense --out sw", r"--dask = 'nonsense'"),
    ("sweep --scenario vibration --resume --restart --out sw", r"--resume|--restart"),
    # -- rack ------------------------------------------------------------------------
    ("rack --render-size 0x0 --render v.mp4", r"--render-size = '0x0'"),
    ("rack --render-fps 1e9 --render v.mp4", r"--render-fps = 1000000000\.0"),
    ("rack --config fifo.toml", r"--config = 'fifo\.toml'"),
    ("rack --config deep.toml", r"--config = 'deep\.toml'"),
    ("rack --config rackneg.toml", r"rack\.cage_mass_kg = -10\.0"),
    ("rack --config rackdrives.toml", r"rack\.drives = 'four'"),
    ("rack --seek-rate 0", r"--seek-rate = 0\.0"),
    ("rack --max-tracks -1", r"--max-tracks = -1"),
    # -- design ----------------------------------------------------------------------
    ("design --out d.txt", r"--out = 'd\.txt'"),
    ("design --out /proc/d.toml", r"--out = '/proc/d\.toml'"),
    ("design --band 200,20 --out d.toml", r"--band = '200,20'"),
    ("design --band a,b --out d.toml", r"--band = 'a,b'"),
    ("design --order 0 --out d.toml", r"--order = 0"),
    ("design --order 99 --out d.toml", r"--order = 99"),
    ("design --extend-to -5 --out d.toml", r"--extend-to = -5\.0"),
    ("design --filter lp999 --out d.toml", r"--filter = 'lp999'"),
    ("design --config fifo.toml --out d.toml", r"--config = 'fifo\.toml'"),
    # -- config ----------------------------------------------------------------------
    ("config", r"--dump"),
    ("config --dump --config fifo.toml", r"--config = 'fifo\.toml'"),
    ("config --dump --config deep.toml", r"--config = 'deep\.toml'"),
    ("config --dump --config neg.toml", r"hda\.mass_kg = -1\.0"),
    ("config --dump", OK),
    ("config --dump --config models/flexible_hda.toml", OK),
    # -- the top level ---------------------------------------------------------------
    ("--version", OK),
    ("", r"COMMAND|required"),
    ("--config x.toml analyze", r"--config"),
]

FIXTURES = {
    "neg.toml": "[hda]\nmass_kg = -1\n",
    "strmass.toml": "[hda]\nmass_kg = '2.5'\n",
    "emptysec.toml": "[hda]\n",
    "unknownsec.toml": "[nosuch]\nx = 1\n",
    "delaybig.toml": "[sensor]\ndelay_s = 1e6\n",
    "rackneg.toml": "[rack]\ncage_mass_kg = -10.0\n",
    "rackdrives.toml": "[rack]\ndrives = 'four'\n",
    "deep.toml": "[" + "a." * 2000 + "b]\n",
    "deeparray.toml": "x = " + "[" * 3000 + "]" * 3000 + "\n",
}


def _setup(folder: Path, repo: Path, fixtures=None) -> None:
    for name, text in {**FIXTURES, **(fixtures or {})}.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if callable(text):  # a fixture made by code (a folder, an archive, bytes)
            text(path)
        elif isinstance(text, bytes):
            path.write_bytes(text)
        else:
            path.write_text(text)
    (folder / "latin1.toml").write_bytes("[hda]\n# caf\xe9\n".encode("latin-1"))
    (folder / "big.toml").write_text(" " * 2_000_000)
    os.mkfifo(folder / "fifo.toml")
    os.mkfifo(folder / "fifo.npz")
    (folder / "models").symlink_to(repo / "models")


def _tree(root: Path) -> set:
    return {str(p.relative_to(root)) for p in root.rglob("*")
            if not str(p.relative_to(root)).startswith("models")}


class _Alarm(Exception):
    pass


def _on_alarm(signum, frame):
    raise _Alarm()


def _start_limits() -> None:
    for sig in (signal.SIGALRM, signal.SIGPROF):
        signal.signal(sig, _on_alarm)
    signal.setitimer(signal.ITIMER_PROF, TIME_LIMIT_S)
    signal.alarm(WALL_LIMIT_S)


def _stop_limits() -> None:
    signal.setitimer(signal.ITIMER_PROF, 0)
    signal.alarm(0)


def run_api_case(code: str, expect, folder: Path) -> tuple[str, str]:
    """The verdict of a Python API call: a TypeError or ValueError matching ``expect``."""
    before = _tree(folder)
    _start_limits()
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            exec(compile(code, "<tour>", "exec"), {"__name__": "__tour__"})  # noqa: S102
    except (_Alarm, MemoryError) as exc:
        return "unbounded", type(exc).__name__
    except (TypeError, ValueError) as exc:
        msg = f"{type(exc).__name__}: {str(exc)[:300]}"
        if _tree(folder) != before:
            return "left files", str(sorted(_tree(folder) - before))
        if expect is OK or "\n" in str(exc) or not re.search(expect, str(exc)):
            return "misleading", msg
        return "clean", msg
    except Exception as exc:  # noqa: BLE001 - an error from inside, not the API's own
        return "traceback", f"{type(exc).__name__}: {str(exc)[:300]}"
    finally:
        _stop_limits()
        gc.collect()
    return ("clean", "") if expect is OK else ("silently accepted", "no error")


def run_case(line: str, expect, folder: Path) -> tuple[str, str]:
    """The verdict of one case and the message it gave."""
    from adcs_mj.cli import main

    if line.startswith("py:"):
        return run_api_case(line[3:].strip(), expect, folder)
    before = _tree(folder)
    out, err = io.StringIO(), io.StringIO()
    code, escaped = None, None
    _start_limits()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(shlex.split(line) + ["--quiet"] if line else [])
            except SystemExit as exc:
                code = exc.code
    except (_Alarm, MemoryError, Exception) as exc:  # noqa: BLE001 - the tour records it
        # keep the kind and the words only: the exception's frames hold what it allocated
        escaped = (type(exc).__name__, str(exc)[:300])
        exc.__traceback__ = None
        del exc
    finally:
        _stop_limits()
        gc.collect()
    text = err.getvalue()
    lines = [ln for ln in text.splitlines() if ln.strip() and ": warning: " not in ln
             and not ln.startswith("[")]
    msg = lines[-1] if lines else ""
    if escaped is not None and escaped[0] in ("_Alarm", "MemoryError"):
        return "unbounded", escaped[0]
    if escaped is not None or "Traceback" in text:
        return "traceback", f"{escaped[0]}: {escaped[1]}" if escaped else msg
    if expect is OK:
        return ("clean", msg) if code in (0, None) else ("misleading", msg or f"exit {code}")
    status = 2
    if isinstance(expect, tuple):  # a documented other status (3: a divergence)
        status, expect = expect
    if code in (0, None):
        return "silently accepted", out.getvalue()[:120].replace("\n", " ")
    if _tree(folder) != before:
        return "left files", str(sorted(_tree(folder) - before))
    if code != status or len(lines) != 1 or not re.search(expect, msg):
        return "misleading", msg
    return "clean", msg


def main(argv=None, cases=None, fixtures=None) -> int:
    """Run ``cases`` (default :data:`CASES`) with ``fixtures`` beside the shared ones."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", metavar="FILE", help="write every case's verdict here")
    p.add_argument("--only", metavar="REGEX", help="run only the matching cases")
    args = p.parse_args(argv)
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT_BYTES, MEMORY_LIMIT_BYTES))
    repo = Path(__file__).resolve().parents[1]
    cases = [c for c in (CASES if cases is None else cases)
             if not args.only or re.search(args.only, c[0])]
    counts: dict[str, int] = {}
    record = []
    cwd = os.getcwd()
    for line, expect in cases:
        with tempfile.TemporaryDirectory(prefix="adcs-tour.",
                                         ignore_cleanup_errors=True) as tmp:
            folder = Path(tmp)
            _setup(folder, repo, fixtures)
            os.chdir(folder)
            try:
                verdict, msg = run_case(line, expect, folder)
            finally:
                os.chdir(cwd)
        counts[verdict] = counts.get(verdict, 0) + 1
        record.append({"case": line, "verdict": verdict, "message": msg})
        if verdict != "clean":
            print(f"{verdict:>17}: adcs-mj {line}\n{'':>19}{msg[:300]}", flush=True)
    print(f"{len(cases)} cases:", ", ".join(f"{v} {counts.get(v, 0)}" for v in (
        "clean", "misleading", "traceback", "silently accepted", "unbounded",
        "left files")))
    if args.json:
        Path(args.json).write_text(json.dumps({"counts": counts, "cases": record}, indent=1))
    return 0 if counts.get("clean", 0) == len(cases) else 1


if __name__ == "__main__":
    sys.exit(main())
