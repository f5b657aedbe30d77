"""Write the bundled model-comparison fit configurations (src/spheroid/configs/fit/
compare-GROUP-LAW.toml): every growth law fitted to the Helmlinger gel group and the
Montel pressure group with the same curves, solver and search budget.

Run from the repository root: python tools/make_comparison_configs.py
"""

from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "src" / "spheroid" / "configs" / "fit"

GROUPS = {
    "gel": {
        "what": "Helmlinger 1997 Fig 1A: free, 0.7 % and 1 % agarose gel (n = 28)",
        "curves": [("helmlinger1997-fig1a", "free", None, '{ kind = "free" }'),
                   ("helmlinger1997-fig1a", "gel-0.7%", None, '{ kind = "gel", c_H = "c_H_07" }'),
                   ("helmlinger1997-fig1a", "gel-1%", None, '{ kind = "gel", c_H = "c_H_1" }')],
        "load": {"c_H_07": (0.01, 5.0, 0.32), "c_H_1": (0.01, 5.0, 0.82)},
        "tumour": "table1",
    },
    "pressure": {
        "what": "Montel 2011 Fig 1b: free, 500, 2000 and 5000 Pa (n = 44)",
        "curves": [("montel2011-fig1b", "free", 100.0, '{ kind = "free" }'),
                   ("montel2011-fig1b", "500Pa", 100.0, '{ kind = "pressure", P_ext = "P_500" }'),
                   ("montel2011-fig1b", "2000Pa", 100.0, '{ kind = "pressure", P_ext = "P_2000" }'),
                   ("montel2011-fig1b", "5000Pa", 100.0, '{ kind = "pressure", P_ext = "P_5000" }')],
        "load": {"P_500": (0.01, 3.0, 0.35), "P_2000": (0.01, 3.0, 0.45),
                 "P_5000": (0.01, 3.0, 0.65)},
        "tumour": "table2",
    },
}

# per law: model, fixed [growth] values, fitted law/tumour parameters (low, high, scale,
# start), fixed tumour parameters (beyond the parameter set); tumour starts per group
LAWS = {
    "paper": dict(model="incompressible", growth={}, free={
        "eta": (0.1, 10.0, "log", None), "k": (0.3, 30.0, "log", None),
        "gamma_c": (0.1, 10.0, "log", None), "L": (10.0, 300.0, "log", None),
        "beta": (0.0, 0.5, "linear", None)}),
    "garcia2017": dict(model="incompressible", growth={}, free={
        "g0": (0.0, 1.0, "linear", 0.06), "g_sigma": (0.0, 10.0, "linear", 0.5)}),
    "budday2015": dict(model="compressible", growth={"J_crit": 1.0, "one_sided": 0.0}, free={
        "G_w": (0.0, 20.0, "linear", 1.0)}, fixed={"K": 10.0}),
    "araujo2004": dict(model="incompressible", growth={"a_eta": 0.25, "a_zeta": 0.25,
                                                       "sigma_ref": 0.2}, free={
        "q0": (0.0, 10.0, "linear", 1.0), "h0": (0.0, 5.0, "linear", 0.1),
        "L": (10.0, 300.0, "log", None)}, fixed={"beta": 0.0}),
    "yan2021": dict(model="incompressible", growth={"n_hill": 2.0}, free={
        "lambda_p": (0.0, 10.0, "linear", 1.0), "lambda_A": (0.0, 5.0, "linear", 0.1),
        "s0": (0.01, 10.0, "log", 0.5), "L": (10.0, 300.0, "log", None)},
        fixed={"beta": 0.0}),
    "greenspan": dict(model="incompressible", growth={"c_N": 0.2, "eps_N": 0.02}, free={
        "lambda_M": (0.0, 10.0, "linear", 1.0), "lambda_A": (0.0, 5.0, "linear", 0.1),
        "lambda_N": (0.0, 5.0, "linear", 0.5), "L": (10.0, 300.0, "log", None)},
        fixed={"beta": 0.0}),
}

PAPER_START = {"gel": {"eta": 0.8, "k": 2.5, "gamma_c": 0.8, "L": 65.0, "beta": 0.0},
               "pressure": {"eta": 1.2, "k": 3.5, "gamma_c": 1.2, "L": 70.0, "beta": 0.06}}

SEARCH = ('method = "multistart"\n'
          'multistart = {{ starts = 2, max_nfev = 12, seed = 1, polish = true, '
          'polish_maxfev = 120, init = [{{ {init} }}] }}\n')


def _fmt(v):
    return repr(float(v))


def main():
    for group, g in GROUPS.items():
        for law, spec in LAWS.items():
            model = spec["model"]
            pset = f"{g['tumour']}-{model}"
            start = {}
            lines = [
                f"# Model comparison: growth law {law!r} fitted to {g['what']}.",
                "# Written by tools/make_comparison_configs.py; every law of the comparison "
                "uses the same",
                "# curves, solver settings and search budget. Tumour parameters the law does "
                "not read are",
                f"# fixed at the paper's set {pset} (reported as ignored in summary.json).",
                f'name = "compare-{group}-{law}"',
                f'description = "growth law {law}: {g["what"]}"',
                f'model = "{model}"',
                'objective = "relative"',
                f'parameter_set = "{pset}"',
                "",
                "[solver]",
                "N = 40",
                "dt_max = 0.05",
                "backend = \"numba\"   # the compiled path for both models",
                "",
            ]
            fixed = dict(spec.get("fixed", {}))
            if fixed:
                lines.append("[fixed]")
                lines += [f"{k} = {_fmt(v)}" for k, v in fixed.items()]
                lines.append("")
            lines.append("[growth]")
            lines.append(f'law = "{law}"')
            lines += [f"{k} = {_fmt(v)}" for k, v in spec["growth"].items()]
            lines += ["", "[[stage]]", 'name = "fit"', "[stage.parameters]"]
            free = dict(spec["free"])
            for name, (lo, hi, scale, st) in free.items():
                lines.append(f'{name} = {{ low = {_fmt(lo)}, high = {_fmt(hi)}, '
                             f'scale = "{scale}" }}')
                start[name] = st if st is not None else PAPER_START[group][name]
            for name, (lo, hi, st) in g["load"].items():
                lines.append(f"{name} = {{ low = {_fmt(lo)}, high = {_fmt(hi)} }}")
                start[name] = st
            lines.append("[stage.search]")
            init = ", ".join(f"{k} = {_fmt(v)}" for k, v in start.items())
            lines.append(SEARCH.format(init=init).rstrip())
            for ds, cond, R0, load in g["curves"]:
                lines += ["[[stage.curves]]", f'dataset = "{ds}"', f'condition = "{cond}"']
                if R0 is not None:
                    lines.append(f"R0 = {_fmt(R0)}")
                lines.append(f"load = {load}")
            (OUT / f"compare-{group}-{law}.toml").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
