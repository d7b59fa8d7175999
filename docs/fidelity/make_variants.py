"""Write the study's presets with a model variant, for docs/fidelity.md.

usage: python3 docs/fidelity/make_variants.py OUT_DIR VARIANT...
writes OUT_DIR/VARIANT/PRESET.toml for the study's eleven presets. Every variant spells out
all of its switches (so it does not depend on what the shipped presets default to); head-on
presets of equal bodies also get numerics.mirror_symmetry = true (exact there, half the work).
`base` is the model as the specification states it: one continuum, compaction history on.
"""
import os
import sys

BASE = {
    "material": {"compaction_history": "true", "shear_strength_law": '"two_thirds_geometric_mean"'},
    "numerics": {"plastic_return": '"benz_asphaug"', "j2_convention": '"half"', "body_interface": '{ kind = "continuum" }'},
    "numerics.artificial_viscosity": {"sirono_switch": "true"},
}
COMPRESSIVE = '{ kind = "compressive" }'
LIMITED = '{ kind = "limited_tension", tension_fraction = 0.1 }'
MERGING = '{ kind = "merging", merge_fraction = 0.5 }'
VARIANTS = {
    "base": {},
    "nohist": {"material": {"compaction_history": "false"}},
    "ygeo": {"material": {"shear_strength_law": '"geometric_mean"'}},
    "radial": {"numerics": {"plastic_return": '"radial_return"'}},
    "avall": {"numerics.artificial_viscosity": {"sirono_switch": "false"}},
    "comp": {"numerics": {"body_interface": COMPRESSIVE}},
    "lt10": {"numerics": {"body_interface": LIMITED}},
    "merge": {"numerics": {"body_interface": MERGING}},
    "frictionless": {"numerics": {"body_interface": '{ kind = "frictionless" }'}},
    "comp_j2full": {"numerics": {"body_interface": COMPRESSIVE, "j2_convention": '"full"'}},
    "nohist_comp": {"material": {"compaction_history": "false"}, "numerics": {"body_interface": COMPRESSIVE}},
    "nohist_lt10": {"material": {"compaction_history": "false"}, "numerics": {"body_interface": LIMITED}},
    "comp_radial": {"numerics": {"body_interface": COMPRESSIVE, "plastic_return": '"radial_return"'}},
    "comp_ygeo": {"material": {"shear_strength_law": '"geometric_mean"'}, "numerics": {"body_interface": COMPRESSIVE}},
    "comp_avall": {"numerics": {"body_interface": COMPRESSIVE}, "numerics.artificial_viscosity": {"sirono_switch": "false"}},
}
PRESETS = [
    "study-v20-b0", "study-v20-b0.2", "study-v20-b0.4", "study-v20-b0.8", "study-v20-b1.2",
    "study-v10-s600-t6000", "study-v10-s600-t600", "study-v10-s6000-t6000", "study-v10-s60000-t6000",
    "study-v10-s60000-t60000", "sirono-3to10",
]
HEAD_ON_EQUAL = [p for p in PRESETS if p == "study-v20-b0" or p.startswith("study-v10")]


def strip_tables(text, names):
    """The preset without the [numerics...] tables, which the variant writes whole."""
    out, skip = [], False
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("["):
            skip = s.strip("[]") in names
        if not skip:
            out.append(line)
    return out


def main():
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scenarios")
    out_dir = sys.argv[1]
    for variant in sys.argv[2:]:
        tables = {k: dict(v) for k, v in BASE.items()}
        for table, fields in VARIANTS[variant].items():
            tables[table].update(fields)
        os.makedirs(os.path.join(out_dir, variant), exist_ok=True)
        for preset in PRESETS:
            text = open(os.path.join(root, preset + ".toml")).read()
            lines = strip_tables(text, ["numerics", "numerics.artificial_viscosity", "numerics.body_interface"])
            out = []
            for line in lines:
                if line.strip().startswith("compaction_history") or line.strip().startswith("shear_strength_law"):
                    continue
                out.append(line)
                if line.strip() == "[material]":
                    out += [f"{k} = {v}" for k, v in tables["material"].items()]
            numerics = dict(tables["numerics"])
            if preset in HEAD_ON_EQUAL:
                numerics["mirror_symmetry"] = "true"
            out.append("[numerics]")
            out += [f"{k} = {v}" for k, v in numerics.items()]
            out.append("[numerics.artificial_viscosity]")
            out += [f"{k} = {v}" for k, v in tables["numerics.artificial_viscosity"].items()]
            with open(os.path.join(out_dir, variant, preset + ".toml"), "w") as f:
                f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
