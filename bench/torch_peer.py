#!/usr/bin/env python3
"""PyTorch peers of `coopnav-bench nn` (the MoE actor) and `coopnav-bench update` (one full
MASAC update), timed the same way, side by side.

Runs ROUNDS rounds; each round runs the coopnav benchmark once and then the PyTorch peer with 1
and 2 threads, so the two share the machine's state (load, clocks) as closely as possible.
Reports the medians over rounds and the ratios. Not a dependency of the library or of CI: it
installs Debian's python3-torch with apt-get if torch is missing.

    python3 bench/torch_peer.py [actor] --bench build/apps/coopnav-bench [--rounds 5] [--json OUT.json]
    python3 bench/torch_peer.py update  --bench build/apps/coopnav-bench [--rounds 5] [--json OUT.json]

actor (must match bench/nn_bench.cpp): batch 128, K 16, d_obs 33, hidden 128, omega 4, 4 experts,
action 3; step = forward, u = mu + exp(log_sigma) * eps,
loss = mean_b sum_a tanh(u)^2 - mean_b sum_a log_sigma, backward, Adam(lr 5e-5).

update (must match bench/update_bench.cpp and MasacLearner::Update, docs/rl.md): 2 agents, replay
batch 128, K 16, hidden 128, 4 experts, critic MLP(72 -> 128 -> 128 -> 1) twice, BC on with
256 samples per agent (128 coop + 128 individual, weights 1/128 and (1/3)/128), beta 0.2:
  1. a' ~ pi_i(o'_i) for both agents (no gradient)
  2. y = r + gamma (1 - d) (min Q'(s', a') - sum_i alpha_i log pi'_i); critic loss = MSE1 + MSE2;
     Adam step of the critic
  3. per agent: a_i ~ pi_i(o_i) (reparameterised), other agents' actions from the batch,
     L = mean(alpha_i log pi_i - min Q(s, a)) + beta * sum_b w_b ||tanh(mu_i(o_b)) - a*_b||^2;
     Adam step of the actor; temperature step on -log_alpha_i mean(log pi_i + target_entropy)
  4. Polyak step of the critic target (tau 0.001)
PyTorch gets its idiomatic fast path: the critic's parameters are frozen during the actor losses
(no weight gradients), and the replay and BC windows of an actor go through one forward pass.
"""
import argparse
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time


def ensure_torch():
    try:
        import torch
        return torch
    except ImportError:
        pass
    system_python = "/usr/bin/python3"
    have = subprocess.run([system_python, "-c", "import torch"], capture_output=True).returncode == 0
    if not have:
        # Debian's torch calls the system BLAS (BLAS_INFO=generic); with the reference BLAS it
        # would be several times slower than a normal PyTorch, so OpenBLAS comes with it.
        print("torch_peer: installing python3-torch and OpenBLAS with apt-get", file=sys.stderr)
        env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
        subprocess.run(["apt-get", "update"], check=True, env=env)
        subprocess.run(["apt-get", "install", "-y", "--no-install-recommends", "python3-torch", "libopenblas0-pthread"],
                       check=True, env=env)
    if os.path.realpath(sys.executable) != os.path.realpath(system_python):
        # Debian's torch belongs to Debian's interpreter (another python3 may come first on PATH).
        os.execv(system_python, [system_python] + sys.argv)
    import torch
    return torch


torch = ensure_torch()
nn = torch.nn


def load_torch_moe():
    """The package's one PyTorch actor and safetensors reader (python/coopnav/torch_moe.py), loaded
    by its path from this source tree: it imports neither the compiled binding nor the package,
    so the peer needs no Python build."""
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python", "coopnav", "torch_moe.py")
    spec = importlib.util.spec_from_file_location("coopnav_torch_moe", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


torch_moe = load_torch_moe()
OBS_DIM = 33  # d_obs of the benchmark shape (bench/nn_bench.cpp, the S6 observation)


def default_actor():
    """The default-shape actor of bench/nn_bench.cpp: d_obs 33, hidden 128, omega 4, 4 experts, action 3."""
    return torch_moe.MoeActor(OBS_DIM)


def median_time(fn, repeats, inner):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        times.append((time.perf_counter() - t0) / inner)
    return statistics.median(times)


def run_torch(threads, repeats, batch=128, window=16):
    torch.set_num_threads(threads)
    torch.manual_seed(0)
    actor = default_actor()
    opt = torch.optim.Adam(actor.parameters(), lr=5e-5)
    x = torch.rand(batch, window, 33) * 2 - 1
    omega = torch.rand(batch, 4) * 2 - 1
    eps = torch.randn(batch, 3)

    def step():
        mu, log_sigma, _ = actor(x, omega)
        u = mu + torch.exp(log_sigma) * eps
        loss = (torch.tanh(u) ** 2).sum(1).mean() - log_sigma.sum(1).mean()
        opt.zero_grad(set_to_none=False)
        loss.backward()
        opt.step()

    for _ in range(3):
        step()
    step_ms = 1e3 * median_time(step, repeats, 10)
    x1, o1 = x[:1].contiguous(), omega[:1].contiguous()

    def infer():
        with torch.inference_mode():
            actor(x1, o1)

    for _ in range(20):
        infer()
    infer_us = 1e6 * median_time(infer, repeats, 500)
    return {"actor_fwd_bwd_ms": step_ms, "actor_infer_us": infer_us}


OMEGA_BEGIN = 29  # obs/layout.hpp: kObsOmegaBegin


def twin_mlp(in_dim, hidden):
    def mlp():
        return nn.Sequential(nn.Linear(in_dim, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(),
                             nn.Linear(hidden, 1))
    return nn.ModuleDict({"q1": mlp(), "q2": mlp()})


def heads(actor, windows):
    """mu, log_sigma of the actor, gated on omega of the newest observation (rl/policy.cpp)."""
    mu, log_sigma, _ = actor(windows, windows[:, -1, OMEGA_BEGIN:OMEGA_BEGIN + 4])
    return mu, log_sigma


def log_prob(u, log_sigma, eps):
    """log pi(tanh(u)) for u = mu + sigma eps, with the tanh correction (rl/policy.cpp)."""
    gauss = (-0.5 * eps ** 2 - log_sigma - 0.918938533204672742).sum(1)
    log_det = (2.0 * (0.693147180559945309 - u - torch.nn.functional.softplus(-2.0 * u))).sum(1)
    return gauss - log_det


def run_torch_update(threads, repeats, agents=2, batch=128, window=16, bc_rows=256, gamma=0.99, tau=0.001,
                     target_entropy=-3.0, beta=0.2):
    torch.set_num_threads(threads)
    torch.manual_seed(0)
    obs = 33
    actors = [default_actor() for _ in range(agents)]
    actor_opts = [torch.optim.Adam(a.parameters(), lr=5e-5) for a in actors]
    log_alphas = [torch.tensor([float(torch.log(torch.tensor(0.2)))], requires_grad=True) for _ in range(agents)]
    alpha_opts = [torch.optim.Adam([la], lr=2e-5) for la in log_alphas]
    critic = twin_mlp(agents * (obs + 3), 128)
    target = twin_mlp(agents * (obs + 3), 128)
    target.load_state_dict(critic.state_dict())
    for p in target.parameters():
        p.requires_grad_(False)
    critic_opt = torch.optim.Adam(critic.parameters(), lr=5e-5)

    windows = [torch.rand(batch, window, obs) for _ in range(agents)]
    next_windows = [torch.rand(batch, window, obs) for _ in range(agents)]
    bc_windows = [torch.rand(bc_rows, window, obs) for _ in range(agents)]
    bc_actions = [torch.rand(bc_rows, 3) * 2 - 1 for _ in range(agents)]
    bc_weights = torch.cat([torch.full((bc_rows // 2,), 1.0 / (bc_rows // 2)),
                            torch.full((bc_rows - bc_rows // 2,), (1.0 / 3.0) / (bc_rows // 2))])
    joint_windows = [torch.cat([w, bw]) for w, bw in zip(windows, bc_windows)]  # one actor pass
    state = torch.rand(batch, agents * obs)
    next_state = torch.rand(batch, agents * obs)
    actions = torch.rand(batch, agents * 3) * 2 - 1
    reward = torch.rand(batch) * 2 - 1
    done = torch.zeros(batch)

    def q_min(net, x):
        return torch.minimum(net["q1"](x), net["q2"](x)).squeeze(1)

    def update():
        alphas = [float(la.exp()) for la in log_alphas]
        with torch.no_grad():  # 1. next actions
            next_a, next_lp = [], []
            for i, a in enumerate(actors):
                eps = torch.randn(batch, 3)
                mu, ls = heads(a, next_windows[i])
                u = mu + ls.exp() * eps
                next_a.append(torch.tanh(u))
                next_lp.append(log_prob(u, ls, eps))
            soft = q_min(target, torch.cat([next_state] + next_a, 1)) - sum(al * lp for al, lp in zip(alphas, next_lp))
            y = reward + gamma * (1 - done) * soft
        x = torch.cat([state, actions], 1)  # 2. critic
        critic_loss = ((critic["q1"](x).squeeze(1) - y) ** 2).mean() + ((critic["q2"](x).squeeze(1) - y) ** 2).mean()
        critic_opt.zero_grad(set_to_none=False)
        critic_loss.backward()
        critic_opt.step()
        for p in critic.parameters():  # 3. actors against the updated critic, critic frozen
            p.requires_grad_(False)
        for i, a in enumerate(actors):
            eps = torch.randn(batch, 3)
            mu, ls = heads(a, joint_windows[i])
            u = mu[:batch] + ls[:batch].exp() * eps
            act = torch.tanh(u)
            lp = log_prob(u, ls[:batch], eps)
            joint = torch.cat([state, actions[:, :3 * i], act, actions[:, 3 * (i + 1):]], 1)
            bc = (bc_weights * ((torch.tanh(mu[batch:]) - bc_actions[i]) ** 2).sum(1)).sum()
            loss = (alphas[i] * lp - q_min(critic, joint)).mean() + beta * bc
            actor_opts[i].zero_grad(set_to_none=False)
            loss.backward()
            actor_opts[i].step()
            alpha_loss = -(log_alphas[i] * (lp.detach() + target_entropy)).mean()
            alpha_opts[i].zero_grad(set_to_none=False)
            alpha_loss.backward()
            alpha_opts[i].step()
        for p in critic.parameters():
            p.requires_grad_(True)
        with torch.no_grad():  # 4. Polyak
            for pt, p in zip(target.parameters(), critic.parameters()):
                pt.mul_(1 - tau).add_(p, alpha=tau)

    for _ in range(3):
        update()
    return {"masac_update_ms": 1e3 * median_time(update, repeats, 3)}


def run_torch_worker(threads, repeats, mode="actor"):
    """One torch measurement in a fresh process, so that OpenMP and OpenBLAS both use exactly
    `threads` threads (OpenBLAS reads its count from the environment at load time)."""
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), OPENBLAS_NUM_THREADS=str(threads), MKL_NUM_THREADS=str(threads))
    out = subprocess.run([sys.executable, os.path.abspath(__file__), mode, "--worker", str(threads), "--repeats",
                          str(repeats)], check=True, env=env, capture_output=True, text=True)
    return json.loads(out.stdout)


def run_coopnav(bench, repeats, suite="nn"):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, suite + ".json")
        subprocess.run([bench, suite, "--repeats", str(repeats), "--json", out], check=True, stdout=subprocess.DEVNULL)
        with open(out) as f:
            return json.load(f)[suite]


def check_checkpoint(build_dir):
    """Loads the actor checkpoint written by the nn tests into the torch module (strict names and
    shapes) and compares its forward pass with libcoopnav's."""
    actor = default_actor()
    actor.load_state_dict(torch_moe.read_torch_tensors(os.path.join(build_dir, "nn_moe_actor.safetensors")), strict=True)
    ref = torch_moe.read_torch_tensors(os.path.join(build_dir, "nn_moe_actor_reference.safetensors"))
    with torch.no_grad():
        mu, log_sigma, gate = actor(ref["window"], ref["omega"])
    errors = {k: float((a - ref[k]).abs().max()) for k, a in (("mu", mu), ("log_sigma", log_sigma), ("gate", gate))}
    ok = all(e < 1e-5 for e in errors.values())
    print(f"checkpoint check: torch load_state_dict(strict=True) ok; max |torch - coopnav| {errors}: "
          f"{'OK' if ok else 'MISMATCH'}")
    return ok


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mode", nargs="?", default="actor", choices=["actor", "update"], help="which peer (default actor)")
    ap.add_argument("--bench", default="build/apps/coopnav-bench", help="path to coopnav-bench")
    ap.add_argument("--rounds", type=int, default=5, help="alternating rounds (medians reported)")
    ap.add_argument("--repeats", type=int, default=5, help="timed repeats inside each run")
    ap.add_argument("--json", help="write the medians and ratios to this file")
    ap.add_argument("--worker", type=int, metavar="THREADS", help=argparse.SUPPRESS)
    ap.add_argument("--check-checkpoint", metavar="BUILD_DIR",
                    help="only load the checkpoint the nn tests leave in BUILD_DIR into torch and compare outputs")
    args = ap.parse_args()
    if args.check_checkpoint:
        sys.exit(0 if check_checkpoint(args.check_checkpoint) else 1)
    if args.worker:
        run = run_torch_update if args.mode == "update" else run_torch
        print(json.dumps(run(args.worker, args.repeats)))
        return
    if args.mode == "update":
        return main_update(args)

    rows = {"coopnav": [], "torch_1t": [], "torch_2t": []}
    for r in range(args.rounds):
        rows["coopnav"].append(run_coopnav(args.bench, args.repeats))
        rows["torch_1t"].append(run_torch_worker(1, args.repeats))
        rows["torch_2t"].append(run_torch_worker(2, args.repeats))
        c, t1, t2 = rows["coopnav"][-1], rows["torch_1t"][-1], rows["torch_2t"][-1]
        print(f"round {r + 1}/{args.rounds}: step ms coopnav {c['actor_fwd_bwd_ms']:.2f} torch1 "
              f"{t1['actor_fwd_bwd_ms']:.2f} torch2 {t2['actor_fwd_bwd_ms']:.2f} | infer us coopnav "
              f"{c['actor_infer_us']:.1f} torch1 {t1['actor_infer_us']:.1f} torch2 {t2['actor_infer_us']:.1f}",
              file=sys.stderr)

    def med(who, key):
        return statistics.median(x[key] for x in rows[who])

    result = {"torch_version": torch.__version__, "rounds": args.rounds,
              "blas": os.path.realpath("/usr/lib/x86_64-linux-gnu/libblas.so.3")}
    for key in ("actor_fwd_bwd_ms", "actor_infer_us"):
        c, t1, t2 = med("coopnav", key), med("torch_1t", key), med("torch_2t", key)
        best = min(t1, t2)
        result[key] = {"coopnav_1t": c, "torch_1t": t1, "torch_2t": t2, "torch_best": best,
                       "speedup_vs_torch_1t": t1 / c, "speedup_vs_torch_best": best / c}
    for key in ("gflops", "gemm_peak_gflops"):
        result[key] = med("coopnav", key)
    result["gemm_fraction"] = result["gflops"] / result["gemm_peak_gflops"]

    print(f"{'':22}{'coopnav 1t':>12}{'torch 1t':>12}{'torch 2t':>12}{'speedup':>12}")
    for key, unit in (("actor_fwd_bwd_ms", "ms"), ("actor_infer_us", "us")):
        v = result[key]
        print(f"{key + ' (' + unit + ')':22}{v['coopnav_1t']:12.2f}{v['torch_1t']:12.2f}{v['torch_2t']:12.2f}"
              f"{v['speedup_vs_torch_best']:11.2f}x")
    print(f"coopnav achieved {result['gflops']:.1f} GFLOP/s = {100 * result['gemm_fraction']:.0f}% of its kernels' "
          f"GEMM rate {result['gemm_peak_gflops']:.1f} GFLOP/s; torch {torch.__version__}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
            f.write("\n")


def main_update(args):
    ours1, ours2, t1, t2 = [], [], [], []
    for r in range(args.rounds):
        c = run_coopnav(args.bench, args.repeats, "update")
        ours2.append(c["masac_update_ms"])
        ours1.append(c["masac_update_ms_1thread"])
        t1.append(run_torch_worker(1, args.repeats, "update")["masac_update_ms"])
        t2.append(run_torch_worker(2, args.repeats, "update")["masac_update_ms"])
        print(f"round {r + 1}/{args.rounds}: update ms coopnav 2t {ours2[-1]:.1f} 1t {ours1[-1]:.1f} | "
              f"torch 1t {t1[-1]:.1f} 2t {t2[-1]:.1f}", file=sys.stderr)
    med = statistics.median
    best = min(med(t1), med(t2))
    result = {"torch_version": torch.__version__, "rounds": args.rounds,
              "blas": os.path.realpath("/usr/lib/x86_64-linux-gnu/libblas.so.3"),
              "update": {"coopnav_2t_ms": med(ours2), "coopnav_1t_ms": med(ours1), "torch_1t_ms": med(t1),
                         "torch_2t_ms": med(t2), "torch_best_ms": best,
                         "speedup_vs_torch_best": best / med(ours2)}}
    u = result["update"]
    print(f"{'':22}{'coopnav 2t':>12}{'coopnav 1t':>12}{'torch 1t':>12}{'torch 2t':>12}{'speedup':>12}")
    print(f"{'masac_update (ms)':22}{u['coopnav_2t_ms']:12.1f}{u['coopnav_1t_ms']:12.1f}{u['torch_1t_ms']:12.1f}"
          f"{u['torch_2t_ms']:12.1f}{u['speedup_vs_torch_best']:11.2f}x")
    print(f"speedup = best torch / coopnav 2 threads; median of {args.rounds} rounds; torch {torch.__version__}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
            f.write("\n")


if __name__ == "__main__":
    main()
