"""Size and speed of the C policy export (``quadgym-export RUN --format c``) for the hover MLP.

Exports a run with the architecture of ``configs/hover_ppo.yaml`` (``policy_kwargs``: 64x64
tanh; by default a 2048-step run trained here, since size and speed do not depend on the
weights' values), then

* compiles ``quadgym_policy.c`` for the Crazyflie 2.x's Cortex-M4F (``arm-none-eabi-gcc
  -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2 -c``) and prints .text,
  .rodata, .data, .bss, flash (.text + .rodata; target <= 32 KB) and RAM (.data + .bss), the
  stack of ``quadgym_policy_act`` (``-fstack-usage``) and the flash of a linked program with
  newlib-nano's libm (what ``tanhf`` adds);
* times ``quadgym_policy_act`` on this host from a C loop (``cc -O2``) over 1000 observations
  of a rollout, best and median of repeats, beside onnxruntime's single-observation call.

Run:  python benchmarks/bench_c_export.py [--run RUN] [--calls N]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from reference import reference_figure  # benchmarks/reference.py (run as a script)

from quadgym.evaluation import PPOAgent
from quadgym.export import OnnxPolicy, export_policy
from quadgym.export.c_build import (
    ARM_GCC,
    CORTEX_M4_FLAGS,
    BuildError,
    build_host,
    cortex_m4_sizes,
    host_ns_per_call,
    parse_size_sysv,
)
from quadgym.export.c_export import export_c
from quadgym.export.extract import verification_observations
from quadgym.training import load_train_config, train

TARGET_FLASH_B = 32 * 1024
TINY = [
    "train.num_envs=4",
    "ppo.n_steps=64",
    "ppo.batch_size=64",
    "ppo.n_epochs=2",
    "train.total_timesteps=2048",
    "train.eval_freq=0",
    "train.checkpoint_freq=0",
    "train.tensorboard=false",
]
# A bare-metal program that calls the policy once, linked with and without that call: the
# difference is the policy plus the libm code it pulls in (newlib-nano, --gc-sections).
LINK_MAIN = """#include "quadgym_policy.h"
volatile float obs[QUADGYM_POLICY_OBS_DIM], act[QUADGYM_POLICY_ACTION_DIM];
int main(void) {
#ifdef CALL_POLICY
    quadgym_policy_act((const float *)obs, (float *)act);
#endif
    return 0;
}
"""


def make_run(tmp: Path) -> Path:
    """A run directory with the hover config's policy architecture (2048 steps of training)."""
    cfg = load_train_config("hover_ppo", TINY)
    print(f"policy_kwargs of configs/hover_ppo.yaml: {cfg.ppo.policy_kwargs}")
    train(cfg, run_dir=tmp / "run", progress_bar=False, log=None)
    return tmp / "run"


def cortex_m4_report(c_dir: Path, tmp: Path) -> None:
    """Section sizes of the Cortex-M4F object, its stack, and the linked flash with libm."""
    try:
        s = cortex_m4_sizes(c_dir, tmp / "policy.o")
    except FileNotFoundError as exc:
        print(f"Cortex-M4F: skipped ({exc})")
        return
    verdict = "meets" if s["flash"] <= TARGET_FLASH_B else "MISSES"
    print(f"Cortex-M4F object ({ARM_GCC} {' '.join(CORTEX_M4_FLAGS)} -c):")
    print(
        f"  .text {s['.text']} B  .rodata {s['.rodata']} B  .data {s['.data']} B  "
        f".bss {s['.bss']} B"
    )
    print(
        f"  flash (.text+.rodata) {s['flash']} B = {s['flash'] / 1024:.1f} KB ({verdict} "
        f"<= {TARGET_FLASH_B // 1024} KB); RAM (.data+.bss) {s['ram']} B"
    )
    su = tmp / "su"
    su.mkdir()
    subprocess.run(
        [
            ARM_GCC,
            "-std=c99",
            *CORTEX_M4_FLAGS,
            "-fstack-usage",
            "-I",
            str(c_dir),
            "-c",
            str(c_dir / "quadgym_policy.c"),
            "-o",
            str(su / "quadgym_policy.o"),
        ],
        check=True,
    )
    for line in (su / "quadgym_policy.su").read_text().splitlines():
        if "quadgym_policy_act" in line:
            print(f"  stack of quadgym_policy_act: {line.split()[-2]} B ({line.split()[-1]})")
    flash = {}
    (tmp / "main.c").write_text(LINK_MAIN)
    for call in (False, True):
        elf = tmp / f"main{int(call)}.elf"
        cmd = [
            ARM_GCC,
            "-std=c99",
            *CORTEX_M4_FLAGS,
            "-ffunction-sections",
            "-fdata-sections",
            "-specs=nano.specs",
            "-specs=nosys.specs",
            "-Wl,--gc-sections",
            "-I",
            str(c_dir),
            *(["-DCALL_POLICY"] if call else []),
            str(tmp / "main.c"),
            str(c_dir / "quadgym_policy.c"),
            "-lm",
            "-o",
            str(elf),
        ]
        try:
            subprocess.run(cmd, check=True, capture_output=True, text=True)
        except subprocess.CalledProcessError as exc:
            print(f"  linked size: skipped (newlib link failed: {exc.stderr.strip()[:200]})")
            return
        out = subprocess.run(
            ["arm-none-eabi-size", "-A", str(elf)], capture_output=True, text=True, check=True
        ).stdout
        flash[call] = parse_size_sysv(out)["flash"]
    print(
        f"  linked with newlib-nano libm (-Wl,--gc-sections): the policy adds "
        f"{flash[True] - flash[False]} B of flash to a bare-metal program"
    )


def host_report(c_dir: Path, run: Path, tmp: Path, calls: int, repeats: int = 5) -> None:
    """Host ns per call of the C function (-O2 loop) and of onnxruntime on one observation."""
    agent = PPOAgent.from_run(run)
    obs = verification_observations(agent, agent.task_config, 1000, seed=0)
    try:
        exe = build_host(c_dir, tmp / "host")
    except (BuildError, FileNotFoundError) as exc:
        print(f"host timing: skipped ({exc})")
        return
    host_ns_per_call(exe, obs, calls // 10)  # warm up
    us = [host_ns_per_call(exe, obs, calls) / 1e3 for _ in range(repeats)]
    print(
        f"host C (cc -O2, {calls} calls over 1000 rollout observations, {repeats} repeats): "
        f"best {min(us):.2f} us, median {statistics.median(us):.2f} us per call"
    )
    export_policy(run, tmp / "p.onnx", verify_samples=32)
    policy, t = OnnxPolicy(tmp / "p.onnx"), []
    for k in range(2000):
        t0 = time.perf_counter()
        policy.act(obs[k % len(obs)])
        t.append(time.perf_counter() - t0)
    print(
        f"host onnxruntime from Python (one observation per call, 2000 calls): median "
        f"{statistics.median(t) * 1e6:.1f} us per call"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, help="an existing run to export (default: train one)")
    parser.add_argument("--calls", type=int, default=200_000, help="timed calls per repeat")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as name:
        tmp = Path(name)
        run = args.run or make_run(tmp)
        result = export_c(run, tmp / "c", verify_samples=256)
        sizes = result.sidecar["network"]["layer_sizes"]
        print(
            f"exported {run}: MLP {' x '.join(map(str, sizes))} "
            f"({', '.join(result.sidecar['network']['activations'])}), {result.n_params} "
            f"float32 parameters = {4 * result.n_params} B"
        )
        cortex_m4_report(tmp / "c", tmp)
        host_report(tmp / "c", run, tmp, args.calls)
    print(f"reference workload: {reference_figure()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
