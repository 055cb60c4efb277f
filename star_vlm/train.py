"""Supervised fine-tuning of a Qwen-VL model on STAR-Bench: next-token cross-entropy on the answer tokens only.

Why a plain loop on `accelerate.Accelerator` instead of TRL's SFTTrainer or HF's Trainer: the whole recipe (task
mixture sampling, answer masking, LR schedule, accumulation, checkpoint/resume) reads top to bottom in one file,
with nothing hidden in a callback; the data order is a deterministic function of the seed and the step, so a
resumed run sees exactly the samples an uninterrupted run would; and `Accelerator` alone gives DDP under
`accelerate launch` / `torchrun` and bf16 autocast on GPUs, with no code changes. SFTTrainer's VLM path relies
on `assistant_only_loss` through the `{% generation %}` template variant and a video-capable processor, neither of
which fits the torchvision-free processor here.

Shapes: input_ids / labels (B, T); pixel_values (sum of patches over the batch's frames, 3*2*16*16);
image_grid_thw (n_frames_in_batch, 3).
"""
from __future__ import annotations

import contextlib
import json
import logging
import math
import shutil
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from star_vlm import SCHEMA_VERSION, __version__
from star_vlm.errors import StarVLMError
from star_vlm.evaluate.records import TASKS, QARecord, read_qa_files
from star_vlm.models.inputs import train_batch
from star_vlm.models.loading import add_lora, load_model, save_model, set_determinism
from star_vlm.models.processor import load_processor, save_processor, set_pixel_budget
from star_vlm.models.tiny import build_tiny
from star_vlm.models.visual import VisualEncoder, VisualOptions
from star_vlm.train_config import TrainConfig

FINAL_DIR = "final"


def task_pools(cfg: TrainConfig) -> dict[str, list[QARecord]]:
    """Training records per task: the configured split and sources, tasks with a positive mixture share."""
    records = read_qa_files(list(cfg.data.qa_files))
    keep = [r for r in records if r.split == cfg.data.split and r.source in cfg.data.sources]
    pools = {}
    for task in TASKS:
        share = getattr(cfg.data.mixture, task)
        pool = [r for r in keep if r.task == task]
        if share > 0 and not pool:
            raise StarVLMError(f"{', '.join(cfg.data.qa_files)}: data.mixture.{task} is {share} but there are no "
                               f"{task} records in split {cfg.data.split!r} from sources {list(cfg.data.sources)}")
        if share > 0:
            pools[task] = pool
    if not pools:
        raise StarVLMError("data.mixture: every task share is 0")
    return pools


def point_key(record: QARecord) -> str:
    """The queried point of a record: its id without the task suffix (the motion and the radial-velocity
    questions of one point share it)."""
    return record.id.rsplit("/", 1)[0]


def motion_classes(pools: dict[str, list[QARecord]], task: str) -> dict[str, list[QARecord]]:
    """{'moving', 'static'}: the records of `task`, by the motion label of the same point (for radial velocity:
    the point's motion question; points without one count as static)."""
    if task == "motion":
        return {label: [r for r in pools["motion"] if r.label == label] for label in ("moving", "static")}
    moving = {point_key(r) for r in pools.get("motion", []) if r.label == "moving"}
    by_class: dict[str, list[QARecord]] = {"moving": [], "static": []}
    for r in pools[task]:
        by_class["moving" if point_key(r) in moving else "static"].append(r)
    return by_class


def sample_sequence(pools: dict[str, list[QARecord]], cfg: TrainConfig, n: int) -> list[QARecord]:
    """`n` records: a task drawn by the mixture shares, then a record uniformly from that task (seeded).

    With `data.balance_motion`, a motion record (and, with `data.balance_velocity`, a radial-velocity record, by
    the motion label of its point) is drawn from 'moving' (probability `data.moving_share`) or 'static' first, so
    the majority (static scenery dominates radar returns, and its one radial velocity, minus the ego speed) cannot
    be learnt as a constant answer.
    """
    tasks = list(pools)
    shares = np.array([getattr(cfg.data.mixture, t) for t in tasks], dtype=float)
    cdf = np.cumsum(shares / shares.sum())
    u = np.random.default_rng(cfg.seed).random((n, 2))  # row i does not depend on n: longer runs extend shorter ones
    drawn = np.minimum(np.searchsorted(cdf, u[:, 0], side="right"), len(tasks) - 1)
    balanced = {t: motion_classes(pools, t) for t in tasks
                if (t == "motion" and cfg.data.balance_motion)
                or (t == "radial_velocity" and cfg.data.balance_velocity and "motion" in pools)}
    balanced = {t: c for t, c in balanced.items() if all(c.values())}
    out = []
    for t, v in zip(drawn, u[:, 1]):
        pool = pools[tasks[t]]
        if tasks[t] in balanced:
            classes, m = balanced[tasks[t]], cfg.data.moving_share
            pool, v = (classes["moving"], v / m) if v < m else (classes["static"], (v - m) / (1 - m))
        out.append(pool[min(int(v * len(pool)), len(pool) - 1)])
    return out


def lr_factor(step: int, cfg: TrainConfig) -> float:
    """Multiplier of the base LR at optimizer step `step` (0-based): linear warmup, then cosine/linear/constant."""
    o = cfg.optim
    if step < o.warmup_steps:
        return (step + 1) / o.warmup_steps
    if o.schedule == "constant":
        return 1.0
    progress = (step - o.warmup_steps) / max(1, o.max_steps - o.warmup_steps)
    decay = 0.5 * (1 + math.cos(math.pi * progress)) if o.schedule == "cosine" else 1 - progress
    return o.min_lr_ratio + (1 - o.min_lr_ratio) * decay


def make_optimizer(params, cfg: TrainConfig) -> torch.optim.AdamW:
    """AdamW per `cfg.optim`, fused (one kernel over all parameters, CPU and CUDA: the per-tensor loop took 7 % of
    a tiny-model step on CPU)."""
    o = cfg.optim
    return torch.optim.AdamW(params, lr=o.lr, betas=o.betas, weight_decay=o.weight_decay, fused=True)


def _build(cfg: TrainConfig, pools: dict[str, list[QARecord]], out: Path, device: torch.device):
    """(model, processor): the checkpoint at model.path, or the tiny model (its processor reused on resume)."""
    if cfg.model.path is not None:
        model, processor = load_model(cfg.model.path, device)
    else:
        texts = [r.question + " " + r.answer for pool in pools.values() for r in pool]
        model, processor = build_tiny(texts, cfg.model.tiny, cfg.seed, cfg.data.min_pixels, cfg.data.max_pixels)
        if (out / "processor").is_dir():  # resume: the tokenizer the checkpoint was trained with
            processor = load_processor(out / "processor", "qwen3_vl")
    set_pixel_budget(processor, cfg.data.min_pixels, cfg.data.max_pixels)
    if cfg.model.lora is not None:
        model = add_lora(model, cfg.model.lora)
    if cfg.model.gradient_checkpointing and device.type == "cuda":
        model.gradient_checkpointing_enable()
    return model, processor


def _checkpoints(out: Path) -> list[Path]:
    """Complete checkpoints, oldest first: `trainer_state.json` is written last, so a run killed while saving
    leaves a directory without it, which resume ignores."""
    done = [p for p in out.glob("checkpoint-*") if (p / "trainer_state.json").is_file()]
    return sorted(done, key=lambda p: int(p.name.split("-")[1]))


def train(cfg: TrainConfig) -> Path:
    """Train per `cfg`; returns the directory of the final model (save_pretrained format, loadable by load_model)."""
    from accelerate import Accelerator

    use_bf16 = cfg.model.bf16 and torch.cuda.is_available() and torch.cuda.is_bf16_supported()
    set_determinism(cfg.torch_threads)
    acc = Accelerator(mixed_precision="bf16" if use_bf16 else "no")
    out = Path(cfg.output_dir)
    pools = task_pools(cfg)
    torch.manual_seed(cfg.seed)
    model, processor = _build(cfg, pools, out, acc.device)
    params = [p for p in model.parameters() if p.requires_grad]
    optimizer = make_optimizer(params, cfg)
    scheduler = torch.optim.lr_scheduler.LambdaLR(optimizer, lambda s: lr_factor(s, cfg))
    model, optimizer = acc.prepare(model, optimizer)
    acc.register_for_checkpointing(scheduler)

    start_step = 0
    existing = _checkpoints(out) if cfg.resume else []
    if existing:
        acc.load_state(str(existing[-1]))
        start_step = json.loads((existing[-1] / "trainer_state.json").read_text())["step"]
    if acc.is_main_process:
        out.mkdir(parents=True, exist_ok=True)
        save_processor(processor, out / "processor")
        (out / "train_config.json").write_text(json.dumps(cfg.model_dump(mode="json"), indent=2) + "\n")

    # Data order: micro-batch m of process p is a fixed slice of one seeded sequence, so resume is exact.
    o, world = cfg.optim, acc.num_processes
    per_micro = o.batch_size * world
    sequence = sample_sequence(pools, cfg, o.max_steps * o.grad_accum_steps * per_micro)

    def micro_batch(m: int) -> list[QARecord]:
        begin = m * per_micro + acc.process_index * o.batch_size
        return sequence[begin:begin + o.batch_size]

    micro_ids = list(range(start_step * o.grad_accum_steps, o.max_steps * o.grad_accum_steps))
    encoder = VisualEncoder(processor, VisualOptions.of(cfg.data))
    encoder.prepare(sorted({r.id: r for r in sequence}.values(), key=lambda r: r.id))
    loader = torch.utils.data.DataLoader(
        micro_ids, batch_size=None, num_workers=cfg.data.num_workers,
        collate_fn=lambda m: train_batch(encoder, micro_batch(m)))
    batches = iter(loader)

    model.train()
    log = (out / "train_log.jsonl").open("a") if acc.is_main_process else None
    bar = tqdm(range(start_step, o.max_steps), initial=start_step, total=o.max_steps, desc="train",
               disable=not acc.is_main_process, dynamic_ncols=True)
    loss_value = float("nan")
    for step in bar:
        total = torch.zeros((), device=acc.device)
        for k in range(o.grad_accum_steps):
            batch = next(batches).to(acc.device)
            sync = k == o.grad_accum_steps - 1
            with acc.no_sync(model) if not sync else contextlib.nullcontext():
                loss = model(**batch).loss / o.grad_accum_steps  # mean CE over this micro-batch's answer tokens
                acc.backward(loss)
            total += loss.detach()
        acc.clip_grad_norm_(params, o.max_grad_norm)
        lr = scheduler.get_last_lr()[0]  # the LR this step uses
        optimizer.step()
        scheduler.step()
        optimizer.zero_grad(set_to_none=True)
        loss_value = float(acc.reduce(total, reduction="mean"))
        bar.set_postfix(loss=f"{loss_value:.4f}", lr=f"{lr:.2e}")
        if log and ((step + 1) % cfg.log_every_steps == 0 or step + 1 == o.max_steps):
            log.write(json.dumps({"step": step + 1, "loss": loss_value, "lr": lr,
                                  "samples": (step + 1) * o.grad_accum_steps * per_micro}) + "\n")
            log.flush()
        if (step + 1) % cfg.save_every_steps == 0 and step + 1 < o.max_steps:
            _save_checkpoint(acc, out, step + 1, cfg.keep_checkpoints)
    if log:
        log.close()

    final = out / FINAL_DIR
    acc.wait_for_everyone()
    if acc.is_main_process:
        meta = {"schema_version": SCHEMA_VERSION, "star_vlm_version": __version__, "seed": cfg.seed,
                "steps": o.max_steps, "final_loss": loss_value, "train_config": cfg.model_dump(mode="json")}
        save_model(acc.unwrap_model(model), processor, final, meta)
    acc.wait_for_everyone()
    return final


def _save_checkpoint(acc, out: Path, step: int, keep: int) -> None:
    """Model, optimizer, scheduler and RNG state under out/checkpoint-STEP; older ones beyond `keep` removed."""
    path = out / f"checkpoint-{step}"
    # The tied input/output embeddings are one tensor saved once; accelerate logs "Removed shared tensor ..." for
    # that on every save. The checkpoint reloads exactly (test_resume_reproduces_an_uninterrupted_run).
    quiet = logging.getLogger("accelerate.utils.other")
    level = quiet.level
    quiet.setLevel(logging.ERROR)
    try:
        acc.save_state(str(path))
    finally:
        quiet.setLevel(level)
    if acc.is_main_process:
        (path / "trainer_state.json").write_text(json.dumps({"step": step}) + "\n")
        for old in _checkpoints(out)[:-keep]:
            shutil.rmtree(old)
    acc.wait_for_everyone()
