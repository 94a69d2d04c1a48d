"""The real LLM on this machine: llama.cpp's server (llama-cpp-python) with Gemma 3 270M.

Measures the server's start, a decision prompt's tokens, the latency per decision (p50, p95),
decisions per second with 1, 4 and 8 scenes decided together (the training lockstep of n_envs
envs) and the prefill that llama.cpp's prompt cache saves on the fixed head of the prompt.

    /usr/bin/python3 bench/real_llm_bench.py [--sarad build/sarad] [--dir build/llm-bench] [--scenes 16]

tools/llm-local.sh installs the server and the model on its first start (7-9 minutes); this
bench stops and starts it to time the start alone. Prints a Markdown table, then the JSON.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import re
import subprocess
import time

SOURCE = pathlib.Path(__file__).resolve().parents[1]
LLM_LOCAL = SOURCE / "tools" / "llm-local.sh"
# llama-cpp-python's log: the tokens reused from the previous prompt, then the prefill of the rest
PREFIX_HIT = re.compile(r"Llama\.generate: (\d+) prefix-match hit, remaining (\d+) prompt tokens to eval")
PREFILL = re.compile(r"prompt eval time =\s+([\d.]+) ms /\s+(\d+) tokens")


def llm_local(command: str, directory: pathlib.Path) -> None:
    subprocess.run([str(LLM_LOCAL), command, str(directory)], check=True, stdout=subprocess.DEVNULL)


def decide(sarad: str, config: pathlib.Path, scenes: int, batch: int) -> dict:
    done = subprocess.run([sarad, "llm", "decide", "--config", str(config), "--scenes", str(scenes), "--batch", str(batch)],
                          check=True, capture_output=True, text=True)
    return json.loads(done.stdout)


def prefix_cache(log: str) -> dict:
    """Per decision request: the head tokens llama.cpp reused and the prefill time that saved."""
    hits, saved_ms, prefill_ms = [], [], []
    lines = log.splitlines()
    for i, line in enumerate(lines):
        hit = PREFIX_HIT.search(line)
        if not hit:
            continue
        for later in lines[i + 1:i + 8]:
            prefill = PREFILL.search(later)
            if prefill:
                ms_per_token = float(prefill.group(1)) / int(prefill.group(2))
                hits.append(int(hit.group(1)))
                saved_ms.append(int(hit.group(1)) * ms_per_token)
                prefill_ms.append(float(prefill.group(1)))
                break
    n = len(hits)
    return {"requests": n, "head_tokens": sum(hits) / n if n else 0, "saved_ms": sum(saved_ms) / n if n else 0,
            "prefill_ms": sum(prefill_ms) / n if n else 0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sarad", default=str(SOURCE / "build" / "sarad"))
    parser.add_argument("--dir", default=str(SOURCE / "build" / "llm-bench"), type=pathlib.Path)
    parser.add_argument("--scenes", type=int, default=16)
    args = parser.parse_args()

    llm_local("start", args.dir)  # installs once
    llm_local("stop", args.dir)
    start = time.monotonic()
    llm_local("start", args.dir)
    start_s = time.monotonic() - start
    config = args.dir / "llm.toml"
    log = args.dir / "server.log"
    try:
        log_start = len(log.read_text())
        by_batch = {batch: decide(args.sarad, config, args.scenes, batch) for batch in (1, 4, 8)}
        cache = prefix_cache(log.read_text()[log_start:])
    finally:
        llm_local("stop", args.dir)

    one = by_batch[1]
    print("| measurement | result |\n|---|---|")
    print(f"| server start (installed) | {start_s:.1f} s |")
    print(f"| prompt tokens of a decision | {one['prompt_tokens_per_request']:.0f} |")
    for batch, out in by_batch.items():
        print(f"| batch {batch}: latency p50 / p95 | {out['latency_s']['p50']:.2f} s / {out['latency_s']['p95']:.2f} s |")
        print(f"| batch {batch}: decisions per second | {out['decisions_per_s']:.2f} |")
    print(f"| prompt cache: head tokens reused per decision | {cache['head_tokens']:.0f} |")
    print(f"| prompt cache: prefill saved per decision | {cache['saved_ms']:.0f} ms (prefill left: {cache['prefill_ms']:.0f} ms) |")
    print(json.dumps({"start_s": start_s, "by_batch": by_batch, "prompt_cache": cache}))


if __name__ == "__main__":
    main()
