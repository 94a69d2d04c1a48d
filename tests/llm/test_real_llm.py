"""Every LLM path of sarad against a real server: llama.cpp's (llama-cpp-python) with Gemma 3 270M.

ctest starts the server (tools/llm-local.sh, a fixture) before these tests and stops it after
them; SARAD_LLM_DIR holds its llm.toml (configs/llm/local-gemma.toml with the port). Answers of
a real model are not deterministic across machines; the assertions are about what sarad does
with them (every decision an available action or a counted fallback, the cache, the report).

SARAD_LLM_BUDGET picks the sizes: "short" (`make test`: every path, a few minutes on 2 cores)
or "long" (`make test-llm-long`, ctest -L llm-long: the sizes behind the README's measurements,
about 20 minutes at 3-5 s per decision and 4-5 s per predictor row).
"""

from __future__ import annotations

import json
import os
import pathlib
import re
import subprocess

import pytest

SOURCE = pathlib.Path(__file__).resolve().parents[2]
SARAD = os.environ["SARAD_BINARY"]
SERVER_CONFIG = pathlib.Path(os.environ["SARAD_LLM_DIR"]) / "llm.toml"
EMBEDDER = ["--set", 'memory.embedder="openai"', "--set", 'memory.embedding_model="gemma-3-270m-embed"',
            "--set", "memory.embedding_dimensions=640"]
PARSE_FAILURES = {"no action", "out of range", "unavailable", "placeholder", "truncated"}
BUDGETS = {
    # scenes decided with structured output / without; the training run's steps, the
    # expert's warm-up steps and exploration share; collision rows per class, test rows at least
    "short": {"scenes": (4, 2), "train_steps": 300, "warmup": 4, "exploration": 0.02, "per_class": 60,
              "test_rows": 10},
    "long": {"scenes": (50, 5), "train_steps": 1000, "warmup": 32, "exploration": 0.01, "per_class": 350,
             "test_rows": 100},
}
BUDGET = BUDGETS[os.environ.get("SARAD_LLM_BUDGET", "short")]


def sarad(*args) -> subprocess.CompletedProcess:
    done = subprocess.run([SARAD, *map(str, args)], capture_output=True, text=True, timeout=1800)
    assert done.returncode == 0, done.stderr + done.stdout
    return done


def llm_config(tmp_path: pathlib.Path, response_format: str, cache: pathlib.Path | None = None) -> pathlib.Path:
    """The server's config with a response format and a cache of the test's own."""
    text = SERVER_CONFIG.read_text()
    text = re.sub(r'cache_path = ".*"', f'cache_path = "{cache or tmp_path / "cache.sqlite"}"', text)
    text = re.sub(r"^response_format = .*\n", "", text, flags=re.M)
    path = tmp_path / f"llm-{response_format}.toml"
    path.write_text(text + f'response_format = "{response_format}"\n')
    return path


def test_ping_reports_the_model_the_latency_and_logprobs(tmp_path):
    out = sarad("llm", "ping", "--config", llm_config(tmp_path, "off")).stdout
    assert re.search(r"^model +\S+", out, re.M), out
    assert re.search(r"^latency +\d+ ms", out, re.M), out
    assert re.search(r"^logprobs yes", out, re.M), out  # the predictor model's answer came with alternatives


# structured output in llama-cpp-python's form (its server refuses OpenAI's "json_schema" type)
STRUCTURED = "json_object"


@pytest.mark.parametrize("response_format, scenes", list(zip((STRUCTURED, "off"), BUDGET["scenes"])))
def test_the_llm_expert_decides_fixed_scenes(tmp_path, response_format, scenes):
    out = json.loads(sarad("llm", "decide", "--config", llm_config(tmp_path, response_format), "--scenes", scenes).stdout)
    print(f"\n{response_format}: {json.dumps(out)}")
    assert out["decisions"] == scenes and out["unavailable_actions"] == 0
    by_source = out["by_source"]
    assert by_source.get("expert", 0) + by_source.get("fallback", 0) == scenes
    assert sum(out["fallback_reasons"].values()) == by_source.get("fallback", 0)  # every fallback has its reason
    if response_format == STRUCTURED:
        assert not PARSE_FAILURES & set(out["fallback_reasons"]), out["fallback_reasons"]
        assert set(out["by_parse_mode"]) == {"json"}, out["by_parse_mode"]


def test_a_training_run_with_the_llm_expert_and_its_rerun_from_the_cache(tmp_path):
    config = llm_config(tmp_path, STRUCTURED, cache=tmp_path / "shared-cache.sqlite")
    summaries = []
    for name in ("first", "second"):
        sarad("train", "--config", SOURCE / "configs" / "expert-d.toml", "--llm", config, "--steps", BUDGET["train_steps"],
              "--set", "run.n_envs=4", "--seed", 0,
              # the expert decides the warm-up steps (rounds of the 4 envs), then a share of
              # epsilon over the next ~10: a decision takes seconds on this CPU
              "--set", f"learning_starts={BUDGET['warmup']}",
              "--set", f"agent.exploration_fraction={BUDGET['exploration']}",
              "--set", "agent.expert_final_eps=0", "--out", tmp_path / name)
        summaries.append(json.loads((tmp_path / name / "summary.json").read_text()))
    first, second = summaries
    assert first["expert"]["kind"] == "llm" and first["expert"]["by_source"].get("expert", 0) > 0
    assert first["expert"]["reflections"] > 0
    assert (tmp_path / "first" / "decisions.jsonl").stat().st_size > 0
    assert (tmp_path / "first" / "reflections.jsonl").stat().st_size > 0
    assert (tmp_path / "shared-cache.sqlite").stat().st_size > 0
    print(f"\nfirst run: {json.dumps(first['llm'])}\nsecond run: {json.dumps(second['llm'])}")
    assert first["llm"]["calls"] > 0
    assert second["llm"]["cache_hits"] == first["llm"]["calls"] and second["llm"]["requests"] == 0


def test_the_llm_collision_predictor_reads_p_yes_from_the_logprobs(tmp_path):
    sarad("collect", "--env", "sarad", "--policy", "mixed", "--per-class", BUDGET["per_class"], "--seed", 13,
          "--out", tmp_path / "data")
    sarad("fit-predictor", "--kind", "gbdt-lr", "--data", tmp_path / "data", "--out", tmp_path / "gbdt-lr.bin")
    sarad("fit-predictor", "--kind", "llm", "--llm", llm_config(tmp_path, "off"), "--fallback", tmp_path / "gbdt-lr.bin",
          "--data", tmp_path / "data", "--out", tmp_path / "llm.bin")
    report = json.loads((tmp_path / "llm.report.json").read_text())
    rows = report["rows"]["test"]
    print(f"\nllm predictor on {rows} test rows: {json.dumps(report['model'])}, fallbacks {report['llm_fallbacks']}")
    assert rows >= BUDGET["test_rows"]
    # Gemma 3 270M is pretrained, not instruction-tuned: asked through /completions (the prompt
    # ends in "Answer:"), yes and no are among its 20 most likely first tokens. A row without them
    # would fall back to the gbdt-lr model (counted).
    assert report["llm_fallbacks"] < rows / 10, report["llm_fallbacks"]
    assert 0 <= report["model"]["roc_auc"] <= 1 and report["model"]["rows"] == rows


def test_the_memory_embeds_with_the_servers_embeddings(tmp_path):
    """The rule expert's memory on the OpenAI embedder: insert (a training run), MMR query, rebuild."""
    memory = tmp_path / "memory.sqlite"
    base_url = re.search(r'base_url = "(.*)"', SERVER_CONFIG.read_text()).group(1)
    sarad("train", "--config", SOURCE / "configs" / "sarad-dgh.toml", "--steps", 24, "--seed", 0,
          "--set", 'shield.mode="off"', "--set", f'memory.memory_path="{memory}"', "--set", "memory.memory_write_prob=0.5",
          *EMBEDDER, "--set", f'llm.base_url="{base_url}"', "--set", 'llm.model="gemma-3-270m"',
          "--set", "run.n_envs=4", "--out", tmp_path / "run")
    stats = json.loads(sarad("memory", "stats", "--memory", memory).stdout)
    print(f"\nmemory: {json.dumps(stats)}")
    assert stats["embedder"] == "openai:gemma-3-270m-embed" and stats["dimension"] == 640
    assert stats["entries"] >= 3
    hits = sarad("memory", "query", "--memory", memory, "--id", 1, "--k", 3).stdout
    similarities = [float(x) for x in re.findall(r"similarity (\S+)", hits)]
    assert len(similarities) == 3 and abs(similarities[0] - 1) < 1e-4, hits  # entry 1 finds itself first
    assert f"{stats['entries']} entries" in sarad("memory", "rebuild", "--memory", memory).stdout
    assert sarad("memory", "query", "--memory", memory, "--id", 1, "--k", 3).stdout == hits  # the rebuilt index answers alike
