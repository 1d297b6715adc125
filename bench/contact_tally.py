#!/usr/bin/env python3
"""Which collisions make a trained policy fail the safety condition xi?

Flies one episode per pair variant of each scenario with examples/trajectory_probe (the
deterministic policy, intervention as the run's eval.intervention sets it) and tallies the
episodes with a contact: who was flying at the first contact (the policy, or the local-optima
intervention's override), how many steps the UAVs were in contact, and the contact types
(S static, A agent-agent, D dynamic obstacle). notebook/notebook.md ("Full curriculum", item 17)
quotes it.

  bench/contact_tally.py PROBE_BIN SEED POLICY[,POLICY...] SCENARIO...

PROBE_BIN: build/examples/example_trajectory_probe; POLICY: a run directory or a checkpoint
file, as coopnav-eval takes them. Prints one row per policy and scenario and a total.
"""
import csv
import io
import subprocess
import sys


def variants(probe, policy, scenario):
    # The probe names the number of variants when asked for one too many.
    out = subprocess.run([probe, policy, scenario, "1000000"], capture_output=True, text=True)
    return int(out.stderr.split("the scenario's ")[1].split()[0])


def episode(probe, policy, scenario, variant, seed):
    out = subprocess.run([probe, policy, scenario, str(variant), seed], capture_output=True, text=True, check=True).stdout
    # One row per agent and step: a step counts once however many UAVs are in contact.
    steps, first_overridden, types = set(), None, set()
    for row in csv.DictReader(io.StringIO(out)):
        contact = {t for t, key in zip("SAD", ("static", "agent_contact", "dynamic")) if row[key] == "1"}
        if contact:
            steps.add(row["step"])
            types |= contact
            if first_overridden is None:
                first_overridden = row["overridden"] == "1"
    return len(steps), first_overridden, types


def main(argv):
    if len(argv) < 4:
        sys.exit(__doc__)
    probe, seed, policies, scenarios = argv[0], argv[1], argv[2].split(","), argv[3:]
    print("policy\tscenario\tvariants\twith contact\tfirst contact under override\tcontact steps per episode\ttypes")
    total = {"episodes": 0, "override": 0, "short": 0, "static_only": 0}
    for policy in policies:
        for scenario in scenarios:
            lengths, override, types = [], 0, set()
            n = variants(probe, policy, scenario)
            for v in range(n):
                steps, first_overridden, t = episode(probe, policy, scenario, v, seed)
                if steps:
                    lengths.append(steps)
                    override += first_overridden
                    types |= t
                    total["static_only"] += t == {"S"}
            total["episodes"] += len(lengths)
            total["override"] += override
            total["short"] += sum(1 for k in lengths if k <= 2)
            print(f"{policy}\t{scenario}\t{n}\t{len(lengths)}\t{override}\t{sorted(lengths)}\t{''.join(sorted(types))}")
    print(f"total: {total['episodes']} episodes with a contact, {total['override']} of them first under the override, "
          f"{total['short']} in contact for at most 2 steps, {total['static_only']} with static contacts only")


if __name__ == "__main__":
    main(sys.argv[1:])
