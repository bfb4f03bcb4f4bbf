"""Section 11: the real accelerometer pair, the ADCS improvement term by term (prose:
s11_sensor_chain.md)."""

from __future__ import annotations

from adcs_mj.studies.report.core import Context, Section
from adcs_mj.viz import plots


def run(ctx: Context) -> dict:
    """Each term of the sensor sheet alone, then all together (MuJoCo)."""
    from adcs_mj.studies.sensor_chain import SPEC_TERMS, chain_improvements

    prose = ctx.prose
    cases = (("x", 80.0),) if ctx.settings.quick else (
        ("x", 20.0), ("x", 80.0), ("x", 150.0), ("y", 80.0), ("random", "rv-enterprise"))
    res = chain_improvements(ctx.cfg, cases, seed=ctx.settings.seed, quiet=True)
    heads = [h if a == "random" else f"{a} {h:g} Hz" for a, h in res["cases"]]
    rows = [[name, *vals] for name, vals in res["rows"].items()]
    terms = "; ".join(
        prose("item.term", term=name, values=", ".join(
            prose("item.value", field=k, value=v) for k, v in over.items()))
        for name, over in SPEC_TERMS.items())
    tables = [ctx.table("improvement", ["accelerometer pair", *heads], rows,
                        amp_g=res["amp_g"], terms=terms)]
    ideal, every = res["rows"]["ideal"], res["rows"]["all together"]
    worst = min((v[0], k) for k, v in res["rows"].items())[1]
    text = prose("text", ideal=ideal[0], case=heads[0], every=every[0], worst=worst)
    figs = [ctx.figure("sensor_chain", plots.plot_chain_improvements(res))]
    return {"text": text, "figures": figs, "tables": tables, "results": res}


SECTION = Section(11, "sensor_chain",
                  "The real accelerometer pair: ADCS improvement term by term", run,
                  "s11_sensor_chain.md")
