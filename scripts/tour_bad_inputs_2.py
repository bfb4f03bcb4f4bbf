"""A second new user's tour, on the harness of ``scripts/tour_bad_inputs.py``.

    PYTHONPATH=. python scripts/tour_bad_inputs_2.py [--json FILE] [--only REGEX]

Cases nobody had listed, across every subcommand of ``adcs-mj --help`` (more on the
stable commands than on simulate and sweep, which other work was changing): wrong types,
empty, huge, negative and NaN values, unknown keys, malformed and oddly encoded files,
folders given as files, conflicting flags, and Python API calls (``py: CODE``: the call
must raise a ``TypeError`` or ``ValueError``, or ``OSError`` for a file, naming the
parameter). Same verdicts and exit status as the first tour.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from tour_bad_inputs import OK, main  # noqa: E402 - the harness beside this script

_F = np.linspace(20.0, 200.0, 40)


def _model_response() -> np.ndarray:
    """The shipped drive's frame x to HDA x response: data the mount fit converges on."""
    from adcs_mj.analytic import HDA_INPUTS, hda_transfer_matrix
    from adcs_mj.config import DriveConfig

    T = hda_transfer_matrix(DriveConfig(), _F, outputs=("x_dd",))
    return T[:, 0, HDA_INPUTS.index("xs_dd")]


_H = _model_response()


def _rows(header: str, *cols) -> str:
    return header + "\n" + "\n".join(",".join(f"{v!r}" for v in map(float, r))
                                     for r in zip(*cols, strict=True)) + "\n"


def _folder(path: Path) -> None:
    path.mkdir()


def _text_npz(path: Path) -> None:
    path.write_text("not an archive\n")


def _npz_one_array(path: Path) -> None:
    np.savez(path, a=np.ones(3))


GOOD_CSV = _rows("freq_hz,hda_x_dd_re,hda_x_dd_im", _F, _H.real, _H.imag)

FIXTURES = {
    # configurations
    "dup.toml": "[hda]\nmass_kg = 1.0\nmass_kg = 2.0\n",
    "infmass.toml": "[hda]\nmass_kg = inf\n",
    "nanmass.toml": "[hda]\nmass_kg = nan\n",
    "boolmass.toml": "[hda]\nmass_kg = true\n",
    "arrmass.toml": "[hda]\nmass_kg = [1.0, 2.0]\n",
    "tablemass.toml": "[hda.mass_kg]\nx = 1\n",
    "hdaint.toml": "hda = 3\n",
    "typo.toml": "[hda]\nmas_kg = 2.0\n",
    "emptyfile.toml": "",
    "comment.toml": "# nothing set\n",
    "binary.toml": bytes(range(256)),
    "bom.toml": b"\xef\xbb\xbf[hda]\nmass_kg = 2.5\n",
    "sensorneg.toml": "[sensor]\ngain_v_per_rad_s2 = -1.0\n",
    "servo0.toml": "[servo]\nsample_rate_hz = 0\n",
    "leadempty.toml": "[servo]\ndetent_lead_num = []\n",
    "timestep0.toml": "[simulation]\ntimestep_s = 0.0\n",
    "hugeint.toml": "[hda]\nmass_kg = 99999999999999999999\n",
    "dirconf.toml": _folder,
    # controller files
    "ctltext.npz": _text_npz,
    "ctlone.npz": _npz_one_array,
    "ctldir.npz": _folder,
    # measurements
    "good.csv": GOOD_CSV,
    "empty.csv": "",
    "header.csv": "freq_hz,hda_x_dd_re,hda_x_dd_im\n",
    "nanrow.csv": GOOD_CSV.replace(f"{float(_F[3])!r},", "nan,", 1),
    "negfreq.csv": _rows("freq_hz,hda_x_dd_re,hda_x_dd_im", -_F, _H.real, _H.imag),
    "dupcol.csv": _rows("freq_hz,hda_x_dd_re,hda_x_dd_re", _F, _H.real, _H.imag),
    "unpaired.csv": _rows("freq_hz,hda_x_dd_re", _F, _H.real),
    "nofreq.csv": _rows("f,hda_x_dd_re,hda_x_dd_im", _F, _H.real, _H.imag),
    "semicolon.csv": GOOD_CSV.replace(",", ";"),
    "latin1.csv": "# caf\xe9\n".encode("latin-1") + GOOD_CSV.encode(),
    "bom.csv": b"\xef\xbb\xbf" + GOOD_CSV.encode(),
    "dir.csv": _folder,
    "act3.csv": "freq_hz,head_position_re,head_position_im\n100,1e-6,0\n200,2e-7,0\n"
                "300,1e-7,0\n",
    "actzero.csv": _rows("freq_hz,head_position_re,head_position_im", _F, 0 * _F, 0 * _F),
    "time3.csv": "t_s,frame_x_dd,hda_x_dd\n0,1,1\n0.001,0,0\n0.002,1,1\n",
    "empty.uff": "",
    "garbage.uff": "    -1\n    58\nnot a dataset\n    -1\n",
    "sens.toml": "[sensor]\nnoise_rms_g = 0.001\n",
}

#: (command line or ``py: CODE``, regex the one error line must match -- or OK)
CASES = [
    # -- analyze: configuration files a user writes by hand --------------------------
    ("analyze --config dup.toml", r"--config = 'dup\.toml' .*TOML"),
    ("analyze --config infmass.toml", r"hda\.mass_kg = inf"),
    ("analyze --config nanmass.toml", r"hda\.mass_kg = nan"),
    ("analyze --config boolmass.toml", r"hda\.mass_kg = True"),
    ("analyze --config arrmass.toml", r"hda\.mass_kg = \[1\.0, 2\.0\]"),
    ("analyze --config tablemass.toml", r"hda\.mass_kg"),
    ("analyze --config hdaint.toml", r"hda = 3|\[hda\]"),
    ("analyze --config typo.toml", r"hda\.mas_kg"),
    ("analyze --config emptyfile.toml", OK),
    ("analyze --config comment.toml", OK),
    ("analyze --config binary.toml", r"--config = 'binary\.toml'"),
    ("analyze --config bom.toml", OK),
    ("analyze --config sensorneg.toml", r"sensor\.gain_v_per_rad_s2 = -1\.0"),
    ("analyze --config servo0.toml", r"servo\.sample_rate_hz = 0"),
    ("analyze --config leadempty.toml", r"servo\.detent_lead_num = \[\]"),
    # the field the user set is named first, with the value as the loader read it
    ("analyze --config hugeint.toml", r"^adcs-mj analyze: error: hda\.mass_kg = 1e\+20 conflicts"),
    ("analyze --config dirconf.toml", r"--config = 'dirconf\.toml' .*folder"),
    ("analyze --config missing.toml", r"--config = 'missing\.toml'"),
    ("analyze --json --config typo.toml", r"hda\.mas_kg"),
    # -- simulate (its options only: the engine is being reworked) --------------------
    ("simulate", r"SCENARIO|scenario|required"),
    ("simulate nosuch", r"nosuch"),
    ("simulate seek --tracks -5 --duration 0.01", OK),  # a seek the other way (ranges.md)
    ("simulate seek --tracks 1e12", r"--tracks = 1e\+12|--tracks = 1000000000000"),
    ("simulate vibration --gain opt2", r"--gain"),
    ("simulate vibration --gain ''", r"--gain"),
    ("simulate vibration --filter ''", r"--filter"),
    ("simulate vibration --duration -1", r"--duration = -1"),
    ("simulate vibration --duration 0", r"--duration = 0"),
    ("simulate vibration --sample-rate nan", r"--sample-rate = nan"),
    ("simulate vibration --timestep -1e-5", r"--timestep = -1e-05"),
    ("simulate vibration --freq 1e9", r"--freq = 1000000000\.0|--freq = 1e\+09"),
    ("simulate vibration --amp 1e9", r"--amp = 1000000000\.0|--amp = 1e\+09"),
    ("simulate vibration --out dir.csv", r"--out = 'dir\.csv'"),
    ("simulate vibration --out run.txt", r"--out = 'run\.txt'"),
    ("simulate vibration --render v.avi", r"--render = 'v\.avi'"),
    ("simulate shock --duration-ms -1", r"--duration-ms = -1"),
    ("simulate shock --duration-ms 1e9", r"--duration-ms = 1000000000\.0"),
    ("simulate random --duration 0.5 --psd ''", r"--psd = ''"),
    ("simulate random --duration 0.5 --psd 10:0.01,100:nan", r"--psd = '10:0\.01,100:nan'"),
    ("simulate random --duration 0.5 --discard 1e9", r"--discard = 1000000000\.0"),
    ("simulate impulse --contact-ms -1", r"--contact-ms = -1"),
    ("simulate windup --seek-ms -5", r"--seek-ms = -5"),
    ("simulate seek --vibration y,80,nan", r"--vibration = 'y,80,nan'"),
    ("simulate seek --vibration ,,", r"--vibration = ',,'"),
    ("simulate vibration --adcs-path nosuch", r"--adcs-path"),
    # -- validate --------------------------------------------------------------------
    ("validate --rack-drives 1e3", r"--rack-drives"),
    ("validate --rack-drives 17", r"--rack-drives = 17"),
    ("validate --rack-drives abc", r"--rack-drives"),
    ("validate --config dup.toml", r"--config = 'dup\.toml'"),
    ("validate --config dir.csv", r"--config = 'dir\.csv'"),
    # -- seek-stats ------------------------------------------------------------------
    ("seek-stats --lengths 10,,20", r"--lengths = '10,,20'"),
    ("seek-stats --lengths -5,10", OK),  # was "expected one argument" (-5,10 read as a flag)
    ("seek-stats --lengths nan", r"--lengths = 'nan'"),
    ("seek-stats --lengths 0", r"--lengths = '0'"),
    ("seek-stats --mix 0", r"--mix = 0"),
    ("seek-stats --mix 1e9", r"--mix"),
    ("seek-stats --mix 100000000", r"--mix = 100000000"),
    ("seek-stats --max-tracks 1000000000000", r"--max-tracks = 1000000000000"),
    ("seek-stats --seed abc", r"--seed"),
    ("seek-stats --sample-rate 0", r"--sample-rate = 0"),
    ("seek-stats --settle-tracks nan", r"--settle-tracks = nan"),
    ("seek-stats --filter lp999", r"--filter"),
    # -- render ----------------------------------------------------------------------
    ("render windup --out v.mp4 --fps 0", r"--fps = 0"),
    ("render windup --out v.mp4 --fps -30", r"--fps = -30"),
    ("render windup --out v.mp4 --fps nan", r"--fps = nan"),
    ("render windup --out v.mp4 --width 0", r"--width = 0"),
    ("render windup --out v.mp4 --width -100", r"--width = -100"),
    ("render windup --out v.mp4 --height 100000", r"--height = 100000"),
    ("render windup --out v.mp4 --tracks -1", OK),  # a seek the other way
    ("render windup --out v.mp4 --tracks 1e12", r"--tracks"),
    ("render vibration --out v.mp4 --freq -80", r"--freq = -80"),
    ("render vibration --out v.mp4 --amp nan", r"--amp = nan"),
    ("render vibration --out v.mp4 --axis z", r"--axis"),
    ("render windup --out v.mp4 --gain nan", r"--gain"),
    ("render windup --out v.mp4 --exaggerate nan", r"--exaggerate = nan"),
    ("render windup --out v.mp4 --exaggerate 1e12",
     r"--exaggerate = 1000000000000\.0 .*quarter turn"),
    ("render windup --out v.gif", r"--out = 'v\.gif'"),
    ("render windup --out dir.csv", r"--out = 'dir\.csv'"),
    ("render windup --out ''", r"--out = ''"),
    # -- reproduce, demo -------------------------------------------------------------
    ("reproduce --out rep --only 99", r"--only = '99'"),
    ("reproduce --out rep --only 1-3", r"--only = '1-3'"),
    ("reproduce --out rep --only 1,,2", r"--only = '1,,2'"),
    ("reproduce --out rep --seed abc", r"--seed"),
    ("reproduce --out good.csv --only 1", r"--out = 'good\.csv'"),
    ("reproduce --out '' --only 1", r"--out = ''"),
    ("demo --out d --tracks 99999", r"--tracks = 99999"),  # beyond the stroke
    ("demo --out d --tracks 1e12", r"--tracks"),
    ("demo --out d --seed abc", r"--seed"),
    ("demo --out good.csv", r"--out = 'good\.csv'"),
    ("demo --out ''", r"--out = ''"),
    # -- bench -----------------------------------------------------------------------
    ("bench --duration 0", r"--duration = 0"),
    ("bench --duration -1", r"--duration = -1"),
    ("bench --duration 1e9", r"--duration = 1000000000\.0"),
    ("bench --worlds 0", r"--worlds = 0"),
    ("bench --worlds -1", r"--worlds = -1"),
    ("bench --threads -1", r"--threads = -1"),
    ("bench --threads 100000", r"--threads = 100000"),
    ("bench --repeats 0", r"--repeats = 0"),
    ("bench --repeats 1e9", r"--repeats"),
    ("bench --batched-repeats 100000000", r"--batched-repeats = 100000000"),
    # -- design ----------------------------------------------------------------------
    ("design --band 20 --out d.toml", r"--band = '20'"),
    ("design --band 20,200,300 --out d.toml", r"--band = '20,200,300'"),
    ("design --band 0,200 --out d.toml", r"--band = '0,200'"),
    ("design --band nan,200 --out d.toml", r"--band = 'nan,200'"),
    ("design --band 20,1e9 --out d.toml", r"--band = '20,1e9'"),
    ("design --order -1 --out d.toml", r"--order = -1"),
    ("design --order 2.5 --out d.toml", r"--order"),
    ("design --extend-to nan --out d.toml", r"--extend-to = nan"),
    ("design --extend-to 100 --out d.toml", r"--extend-to = 100"),
    ("design --adcs-path analog --out d.toml", r"--adcs-path"),
    ("design --out ''", r"--out = ''"),
    ("design --out dirconf.toml", r"--out = 'dirconf\.toml'"),
    ("design --config dup.toml --out d.toml", r"--config = 'dup\.toml'"),
    # -- rack ------------------------------------------------------------------------
    ("rack --drives 0", r"--drives = 0"),
    ("rack --drives 17", r"--drives = 17"),
    ("rack --drives -1", r"--drives = -1"),
    ("rack --drives 2 --victim 5", r"--victim = 5"),
    ("rack --victim -1", r"--victim = -1"),
    ("rack --seek-rate nan", r"--seek-rate = nan"),
    ("rack --seek-rate 1e9", r"--seek-rate = 1000000000\.0"),
    ("rack --max-tracks 0", r"--max-tracks = 0"),
    ("rack --duration 0", r"--duration = 0"),
    ("rack --duration 1e9", r"--duration = 1000000000\.0"),
    ("rack --gain nan", r"--gain"),
    ("rack --write-fault -1", r"--write-fault = -1"),
    ("rack --workload nosuch", r"--workload"),
    ("rack --cage nosuch", r"--cage"),
    ("rack --render v.mp4 --render-size 64", r"--render-size = '64'"),
    ("rack --render v.mp4 --render-size axb", r"--render-size = 'axb'"),
    ("rack --render v.mp4 --render-fps 0", r"--render-fps = 0"),
    # -- sweep (its command line only) -----------------------------------------------
    ("sweep --scenario nosuch --out sw", r"nosuch"),
    ("sweep --scenario vibration --grid freq=abc --out sw", r"--grid = 'freq=abc'"),
    ("sweep --scenario vibration --grid nosuch=1,2 --out sw", r"nosuch"),
    ("sweep --scenario vibration --grid freq=10:100:-5 --out sw", r"--grid = 'freq=10:100:-5'"),
    ("sweep --scenario vibration --mc -5 --vary K_t=tol:0.03 --out sw", r"--mc = -5"),
    ("sweep --scenario vibration --vary nosuch=tol:0.03 --mc 5 --out sw", r"nosuch"),
    ("sweep --scenario vibration --vary K_t=tol:-1 --mc 5 --out sw", r"--vary"),
    ("sweep --scenario vibration --vary K_t=tol:nan --mc 5 --out sw", r"--vary"),
    ("sweep --scenario vibration --set hda.mass_kg=abc --out sw", r"hda\.mass_kg"),
    ("sweep --scenario vibration --set nosuch.field=1 --out sw", r"nosuch\.field"),
    ("sweep --scenario vibration --set hda.mass_kg=-1 --out sw", r"hda\.mass_kg = -1"),
    ("sweep --scenario vibration --out good.csv", r"--out = 'good\.csv'"),
    ("sweep --study nosuch --out sw", r"--study|nosuch"),
    # -- score -----------------------------------------------------------------------
    ("score nosuch", r"nosuch|benchmark"),
    ("score ieej-2022 --case 0", r"--case = 0"),
    ("score ieej-2022 --case 10", r"--case = 10"),
    ("score ieej-2022 --case -1", r"--case = -1"),
    ("score ieej-2022 --case abc", r"--case = 'abc'"),
    ("score ieej-2022 --case 1.5", r"--case = '1\.5'"),
    ("score ieej-2022 --adcs nosuch", r"--adcs"),
    ("score ieej-2022 --engine nosuch", r"--engine"),
    ("score ieej-2022 --case 1 --controller ''", r"--controller = ''"),
    ("score ieej-2022 --case 1 --controller ctltext.npz", r"--controller = 'ctltext\.npz'"),
    ("score ieej-2022 --case 1 --controller ctlone.npz", r"--controller = 'ctlone\.npz'"),
    ("score ieej-2022 --case 1 --controller ctldir.npz", r"--controller = 'ctldir\.npz'"),
    ("score ieej-2022 --case 1 --workers 0", r"--workers = 0"),
    ("score ieej-2022 --case 1 --workers -1", r"--workers = -1"),
    ("score ieej-2022 --case 1 --out good.csv", r"--out = 'good\.csv'"),
    ("score ieej-2022 --case 1 --sensor-config sens.toml", r"--sensor-config = 'sens\.toml'"),
    ("score ieej-2022 --config dup.toml", r"--config = 'dup\.toml'"),
    # -- identify --------------------------------------------------------------------
    ("identify --out fit.toml", r"--shaker|--actuator-frf"),
    ("identify --shaker x=good.csv", r"--out"),
    ("identify --shaker x=empty.csv --out fit.toml", r"--shaker x=empty\.csv"),
    ("identify --shaker x=header.csv --out fit.toml", r"--shaker x=header\.csv"),
    ("identify --shaker x=nanrow.csv --out fit.toml", r"--shaker x=nanrow\.csv.* = 'nan'"),
    ("identify --shaker x=negfreq.csv --out fit.toml", r"--shaker x=negfreq\.csv.*freq_hz"),
    ("identify --shaker x=dupcol.csv --out fit.toml", r"--shaker x=dupcol\.csv.*hda_x_dd_re"),
    ("identify --shaker x=unpaired.csv --out fit.toml", r"hda_x_dd_im"),
    ("identify --shaker x=nofreq.csv --out fit.toml", r"--shaker x=nofreq\.csv.*freq_hz"),
    ("identify --shaker x=semicolon.csv --out fit.toml", r"--shaker x=semicolon\.csv"),
    ("identify --shaker x=latin1.csv --out fit.toml", r"--shaker x=latin1\.csv.*UTF-8"),
    ("identify --shaker x=dir.csv --out fit.toml", r"x=dir\.csv"),
    ("identify --shaker x=missing.csv --out fit.toml", r"x=missing\.csv"),
    ("identify --shaker z=good.csv --out fit.toml", r"--shaker = 'z=good\.csv'"),
    ("identify --shaker good.csv --out fit.toml", r"--shaker = 'good\.csv'"),
    ("identify --shaker =good.csv --out fit.toml", r"--shaker = '=good\.csv'"),
    ("identify --shaker x=good.csv --shaker x=good.csv --out fit.toml", r"--shaker"),
    ("identify --shaker x=empty.uff --out fit.toml", r"empty\.uff"),
    ("identify --shaker x=garbage.uff --out fit.toml", r"garbage\.uff"),
    ("identify --actuator-frf act3.csv --out fit.toml", r"--actuator-frf"),
    ("identify --actuator-frf actzero.csv --out fit.toml", r"--actuator-frf"),
    ("identify --actuator-frf good.csv --out fit.toml", r"--actuator-frf"),
    ("identify --actuator-frf act3.csv --modes 0 --out fit.toml", r"--modes = '?0"),
    ("identify --actuator-frf act3.csv --modes -1 --out fit.toml", r"--modes"),
    ("identify --actuator-frf act3.csv --modes abc --out fit.toml", r"--modes"),
    ("identify --actuator-frf act3.csv --max-modes 0 --out fit.toml", r"--max-modes = 0"),
    ("identify --shaker-time x=time3.csv --out fit.toml", r"--shaker-time"),
    ("identify --shaker-time x=time3.csv --nperseg 0 --out fit.toml", r"--nperseg = 0"),
    ("identify --shaker x=good.csv --out fit.txt", r"--out = 'fit\.txt'"),
    ("identify --shaker x=good.csv --out fit.toml --plot fit.jpg", r"--plot = 'fit\.jpg'"),
    # -- config and the top level ----------------------------------------------------
    ("config --dump --config dup.toml", r"--config = 'dup\.toml'"),
    ("config --dump --config bom.toml", OK),
    ("config --dump --config emptyfile.toml", OK),
    ("config --dump --config dir.csv", r"--config = 'dir\.csv'"),
    ("config --dump --json", OK),
    ("nosuch", r"nosuch"),
    ("--help", OK),
    ("score --help", OK),
    ("identify --help", OK),
    # -- the Python API --------------------------------------------------------------
    ("py: import adcs_mj; adcs_mj.load_config('missing.toml')", r"missing\.toml"),
    ("py: import adcs_mj; adcs_mj.load_config('dup.toml')", r"dup\.toml"),
    ("py: import adcs_mj; adcs_mj.load_config('typo.toml')", r"hda\.mas_kg"),
    ("py: import adcs_mj; adcs_mj.load_config(b'models/thesis_drive.toml')", r"path"),
    ("py: import adcs_mj as a; a.Simulator(a.default_config(), "
     "a.scenarios.seek(50), gain='abc')", r"gain = 'abc'"),
    ("py: import adcs_mj as a; a.Simulator(a.default_config(), "
     "a.scenarios.seek(50), gain=[1.0])", r"gain = \[1\.0\]"),
    # filter=5 is a documented form (a 5 Hz corner) and runs; a corner <= 0 is not
    ("py: import adcs_mj as a; a.Simulator(a.default_config(), "
     "a.scenarios.seek(50), filter=-5)", r"filter = -5"),
    ("py: import adcs_mj as a; a.Simulator(a.default_config(), "
     "a.scenarios.seek(50), filter='lp999')", r"filter = 'lp999'"),
    ("py: import adcs_mj as a; a.Simulator(a.default_config(), "
     "a.scenarios.seek(50), seed='x')", r"seed"),
    ("py: import adcs_mj as a; a.scenarios.vibration('q', 80.0, 0.5)", r"axis = 'q'"),
    ("py: import adcs_mj as a; a.scenarios.vibration('x', -80.0, 0.5)", r"freq"),
    ("py: import adcs_mj as a; a.scenarios.vibration('x', '80', 0.5)", r"freq"),
    ("py: import adcs_mj as a; a.scenarios.seek(-5)", OK),  # the other way
    ("py: import adcs_mj as a; a.scenarios.seek('400')", r"tracks = '400'"),
    ("py: import adcs_mj as a; a.scenarios.seek(0)", r"tracks = 0"),
    ("py: import adcs_mj as a; a.scenarios.seek(float('nan'))", r"tracks = nan"),
    ("py: import adcs_mj as a; a.scenarios.impulse('x', float('inf'))", r"amp = inf"),
    ("py: import adcs_mj as a; a.scenarios.windup(-14.0)", r"seek_ms = -14"),
    ("py: import adcs_mj as a; a.scenarios.shock('x', 100.0, -1.0)", r"duration_ms = -1"),
    ("py: from adcs_mj.config import with_overrides, default_config as d; "
     "with_overrides(d(), {'hda.nosuch': 1})", r"hda\.nosuch"),
    ("py: from adcs_mj.config import with_overrides, default_config as d; "
     "with_overrides(d(), {'hda.mass_kg': '2'})", r"hda\.mass_kg = '2'"),
    ("py: from adcs_mj.config import with_overrides, default_config as d; "
     "with_overrides(d(), {5: 1})", r"5"),
    ("py: from adcs_mj.viz import plots; from adcs_mj.config import DriveConfig; "
     "plots.plot_frf(DriveConfig(), [-1.0, 10.0])", r"freq"),
    ("py: from adcs_mj.viz import plots; plots.plot_frf('models/thesis_drive.toml')",
     r"cfg"),
    ("py: from adcs_mj.viz import plots; plots.plot_gain_error([], [])", r"errors"),
    ("py: from adcs_mj.viz import plots; plots.plot_runs([])", r"runs"),
]

if __name__ == "__main__":
    sys.exit(main(cases=CASES, fixtures=FIXTURES))
