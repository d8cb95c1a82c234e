"""A law flown under each rule against several intruders, on the same draws (how `escape`'s rule was
chosen on the design spec; docs/laws.md, "Several intruders"; a benchmark, never a test).

    python benchmarks/intruder_rules.py [--spec multi-intruder-design-v1] [--laws escape,sided]
        [--rules first-engaged,sum] [--sensors camera-good,ideal] [--n 10000] [--seed 1]

Each law is registered once more under every rule that is not its own (``dataclasses.replace`` of its
declaration, named ``LAW-RULE``), and all are flown by :func:`losca.evaluation.compare.compare_laws` on
the same encounters. Prints one line per sensor and law: risk ratio [95 % CI], induced NMACs, mean extra
path [m]. Refuses a held-out spec: rules are chosen on design specs.
"""

from __future__ import annotations

import argparse
import dataclasses


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", default="multi-intruder-design-v1")
    parser.add_argument("--laws", default="escape,sided")
    parser.add_argument("--rules", default="first-engaged,sum")
    parser.add_argument("--sensors", default="camera-good,ideal")
    parser.add_argument("--n", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    from losca.evaluation.compare import compare_laws
    from losca.evaluation.encounters import load_campaign_spec
    from losca.evaluation.tuning import HELD_OUT_SPECS
    from losca.flight.laws import INTRUDER_RULES, get_law, make_law, register_law
    from losca.flight.sensors import sensor_profile

    if args.spec in HELD_OUT_SPECS:
        parser.error(f"--spec {args.spec} is held out; choose a rule on a design spec")
    rules = args.rules.split(",")
    unknown = [rule for rule in rules if rule not in INTRUDER_RULES]
    if unknown:
        parser.error(f"--rules: unknown {unknown}; choose from {', '.join(INTRUDER_RULES)}")
    spec = load_campaign_spec(args.spec)
    names = []
    for name in args.laws.split(","):
        law = get_law(name)
        for rule in rules:
            if rule == law.intruders:
                names.append(name)
            else:
                names.append(register_law(dataclasses.replace(law, name=f"{name}-{rule}", intruders=rule)).name)
    laws = [make_law(name) for name in names]
    for sensor in args.sensors.split(","):
        for result in compare_laws(spec, laws, sensor_profile(sensor), args.n, args.seed):
            s = result.summary
            low, high = s["risk_ratio_ci"]
            print(
                f"{sensor} {result.law}: {s['risk_ratio']:.3g} [{low:.3g}, {high:.3g}], {s['induced_nmac']:.0f}, {s['extra_path_length_mean']:.0f} m",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
