"""Sharded generation: scenes spread over a local process pool or a Ray cluster, merged into one dataset.

A scene's files depend on the seed and the scene index only, except its instance maps, whose values index the
dataset-wide truth/instances.json: that registry lists every body in scene order, first seen first, so scene s
needs the bodies of scenes 0..s-1. A sharded run therefore makes two passes over each chunk of scenes:
  1. traffic: each worker simulates a scene's traffic at every sensor time and returns the bodies it meets (in
     first-seen order) with the pickled snapshots;
  2. sensors: the registry is extended with those lists in scene order (what a one-process run builds as it goes),
     and each worker renders, senses and writes its scene from the snapshots (no second traffic simulation),
     writing the scene's files and its fragment under .simradar/.
The merge (`simradar.export.dataset.assemble`) then builds the tables, tokens, chains and truth lists from the
fragments, atomically, exactly as a one-process run does: the output is byte-identical for any worker count and
either backend. A worker that dies mid-scene (killed, out of memory) costs that scene only: the local pool starts
a new worker and reruns it (at most MAX_ATTEMPTS times), Ray retries the task; scenes without a fragment are redone
by `simradar generate --resume` after anything worse.
"""
from __future__ import annotations

import multiprocessing
import pickle
from collections import deque
from multiprocessing.connection import wait
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

from simradar.errors import SimulationInputError

MAX_ATTEMPTS = 3  # runs of one task before a local run gives up (a task that keeps killing its worker)
CHUNK_PER_WORKER = 2  # scenes per worker in each chunk: bounds the snapshots held between the passes
WORKER_PRELOAD = ("simradar.parallel", "simradar.generate", "simradar.camera.render", "simradar.radar.model",
                  "simradar.traffic.simulation", "simradar.export.scene_writer", "simradar.lidar.model")


class WorkerLostError(RuntimeError):
    """A task killed its worker MAX_ATTEMPTS times."""


class Backend:
    """Where tasks run: `workers` local processes, or the Ray cluster at `ray_address` ('auto': the running one,
    'local': a new one in this process with `workers` CPUs). A context manager: the local workers live until exit."""

    def __init__(self, workers: int = 1, ray_address: str | None = None) -> None:
        self.workers, self.ray_address = workers, ray_address
        self._pool: LocalPool | None = None

    def __enter__(self) -> "Backend":
        if self.ray_address is None:
            self._pool = LocalPool(self.workers)
        else:
            _ray(self.ray_address, self.workers if self.workers > 1 else None)
        return self

    def __exit__(self, *exc) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool = None

    def concurrency(self) -> int:
        """Tasks that run at once: the local workers, or the Ray cluster's CPUs (unless `workers` says fewer)."""
        if self.ray_address is None:
            return self.workers
        ray = _ray(self.ray_address, self.workers if self.workers > 1 else None)
        cpus = int(ray.cluster_resources().get("CPU", 1))
        return min(self.workers, cpus) if self.workers > 1 else max(cpus, 1)

    def map(self, fn: Callable, items: list[tuple]) -> Iterator[tuple[int, Any]]:
        """(position, fn(*items[position])) as tasks finish, in any order."""
        if self.ray_address is not None:
            return _map_ray(fn, items, self.ray_address)
        if self._pool is None:
            raise RuntimeError("Backend.map outside `with Backend(...)`")
        return self._pool.map(fn, items)


# ---- the two passes --------------------------------------------------------------------------------------------
def traffic_pass(config: Any, scene_index: int) -> tuple[list[str], bytes]:
    """Simulate one scene's traffic: (bodies in first-seen order over its camera frames, pickled snapshots)."""
    from simradar.generate import scene_plan, scene_traffic

    traffic = scene_traffic(config, scene_index)
    snapshots, ids, seen = [], [], set()
    for timestamp_us, sensor, _ in scene_plan(config, scene_index).events():
        snapshot = traffic.snapshot(timestamp_us)
        snapshots.append(snapshot)
        if sensor == "camera":  # the bodies SceneWriter.instance_index registers, in the same order
            for body_id in snapshot.vehicles.ids + snapshot.scenery.ids:
                if body_id not in seen:
                    seen.add(body_id)
                    ids.append(body_id)
    return ids, pickle.dumps(snapshots, protocol=pickle.HIGHEST_PROTOCOL)


def sensor_pass(root: str, config: Any, scene_index: int, index: dict[str, int], snapshots: bytes) -> dict:
    """Render, sense and write one scene from its snapshots, with the dataset-wide `index` of its bodies."""
    from simradar.export.dataset import SceneInstances
    from simradar.generate import generate_scene

    return generate_scene(Path(root), config, scene_index, SceneInstances.fixed(index),
                          snapshots=pickle.loads(snapshots))


def generate_sharded(root: Path, config: Any, fragments: dict[int, dict | None], backend: Backend,
                     scene_done: Callable[[int], None]) -> None:
    """Generate the scenes whose fragment is None; `fragments` gets every new one (also written under .simradar/)."""
    from simradar.export import layout
    from simradar.export.dataset import InstanceRegistry
    from simradar.export.files import write_json_atomic

    registry, registered = InstanceRegistry(), 0  # holds the bodies of scenes 0 .. registered - 1
    chunk = CHUNK_PER_WORKER * backend.concurrency()
    pending = sorted(i for i, f in fragments.items() if f is None)
    for start in range(0, len(pending), chunk):
        scenes = pending[start : start + chunk]
        traffic = dict(_gather(backend, traffic_pass, [(config, i) for i in scenes], scenes))
        for scene_index in range(registered, scenes[-1] + 1):  # in scene order, as a one-process run does
            done = fragments[scene_index]
            registry.extend(done["instances"] if done is not None else traffic[scene_index][0])
        registered = scenes[-1] + 1
        jobs = [(str(root), config, i, {b: registry.mapping[b] for b in traffic[i][0]}, traffic[i][1]) for i in scenes]
        for scene_index, fragment in _gather(backend, sensor_pass, jobs, scenes, scene_done):
            # On a shared filesystem the worker wrote this fragment already; on per-node folders this is the
            # driver's copy, from which the merge builds the tables (see docs/SCALE.md).
            write_json_atomic(Path(root) / layout.fragment_path(scene_index), fragment)
            fragments[scene_index] = fragment


def _gather(backend: Backend, fn: Callable, items: list[tuple], keys: list[int],
            done: Callable[[int], None] = lambda i: None) -> Iterable[tuple[int, Any]]:
    results = {}
    for position, result in backend.map(fn, items):
        results[keys[position]] = result
        done(keys[position])
    return [(k, results[k]) for k in keys]


# ---- local process pool ----------------------------------------------------------------------------------------
def _serve(conn) -> None:
    """Worker loop: receive (fn, args), send ('ok', result) or ('error', exception, traceback text)."""
    import traceback

    import cv2

    cv2.setNumThreads(1)  # one scene per core: OpenCV's own threads would only contend with the other workers

    while True:
        task = conn.recv()
        if task is None:
            return
        fn, args = task
        try:
            conn.send(("ok", fn(*args)))
        except Exception as exc:  # sent to the parent, which raises it there
            conn.send(("error", exc, traceback.format_exc()))


class _Slot:
    def __init__(self, context) -> None:
        self.conn, child = context.Pipe()
        self.process = context.Process(target=_serve, args=(child,), daemon=True)
        self.process.start()
        child.close()
        self.position: int | None = None

    def stop(self) -> None:
        try:
            self.conn.send(None)
        except (BrokenPipeError, OSError):
            pass
        self.process.join(timeout=5)
        if self.process.is_alive():
            self.process.kill()
        self.conn.close()


class LocalPool:
    """`workers` worker processes kept for the whole run (their caches, such as the camera constants, with them).

    One task per worker at a time, each told to its worker directly, so the parent always knows what a dead
    worker was doing: that task is rerun on a fresh worker (MAX_ATTEMPTS runs at most). Workers fork from a server
    process that imported the simulator once (not from this parent, which may hold threads: tqdm, OpenCV)."""

    def __init__(self, workers: int) -> None:
        self._context = multiprocessing.get_context("forkserver")
        self._context.set_forkserver_preload(list(WORKER_PRELOAD))
        self._slots = [_Slot(self._context) for _ in range(workers)]

    def close(self) -> None:
        for slot in self._slots:
            slot.stop()

    def map(self, fn: Callable, items: list[tuple]) -> Iterator[tuple[int, Any]]:
        """(position, fn(*items[position])) as tasks finish."""
        queue, attempts = deque(range(len(items))), [0] * len(items)
        slots = self._slots

        def assign(slot: _Slot) -> None:
            slot.position = queue.popleft() if queue else None
            if slot.position is not None:
                attempts[slot.position] += 1
                slot.conn.send((fn, items[slot.position]))

        for slot in slots:
            assign(slot)
        while any(s.position is not None for s in slots):
            busy = [s for s in slots if s.position is not None]
            ready = set(wait([s.conn for s in busy] + [s.process.sentinel for s in busy]))
            for k, slot in enumerate(slots):
                if slot.position is None or not (slot.conn in ready or slot.process.sentinel in ready):
                    continue
                message = None
                if slot.conn.poll():
                    try:
                        message = slot.conn.recv()
                    except (EOFError, OSError):
                        message = None
                if message is None:  # the worker died with this task
                    lost = slot.position
                    slot.stop()
                    slots[k] = slot = _Slot(self._context)
                    if attempts[lost] >= MAX_ATTEMPTS:
                        raise WorkerLostError(f"task {lost} of {fn.__name__} killed its worker {attempts[lost]} "
                                              "times")
                    queue.appendleft(lost)
                    assign(slot)
                    continue
                if message[0] == "error":
                    _, exc, text = message
                    slot.position = None
                    if isinstance(exc, SimulationInputError):
                        raise exc
                    raise RuntimeError(f"{fn.__name__} failed in a worker:\n{text}") from exc
                position = slot.position
                assign(slot)
                yield position, message[1]


# ---- Ray -------------------------------------------------------------------------------------------------------
def _ray(address: str, cpus: int | None = None):
    """The ray module, connected to `address` (an existing `ray.init` in this process is kept as it is); 'local'
    starts a Ray instance in this process with `cpus` CPUs (None: all)."""
    try:
        import ray
    except ImportError:
        raise SimulationInputError("--ray needs Ray: pip install 'simradar-star-vlm[ray]'") from None
    if not ray.is_initialized():
        try:  # 'local' starts a Ray here (what star-vlm bench --ray local does too)
            ray.init(address=address, log_to_driver=False, **({"num_cpus": cpus} if address == "local" else {}))
        except ConnectionError as exc:
            raise SimulationInputError(f"--ray {address}: no Ray cluster there ({exc})") from None
    return ray


def _map_ray(fn: Callable, items: list[tuple], address: str) -> Iterator[tuple[int, Any]]:
    """Run fn(*item) as Ray tasks (1 CPU each; Ray reruns a task whose worker dies, up to MAX_ATTEMPTS times)."""
    ray = _ray(address)
    remote = ray.remote(num_cpus=1, max_retries=MAX_ATTEMPTS - 1)(fn)
    refs = {remote.remote(*item): position for position, item in enumerate(items)}
    while refs:
        ready, _ = ray.wait(list(refs), num_returns=1)
        for ref in ready:
            position = refs.pop(ref)
            try:
                result = ray.get(ref)
            except SimulationInputError as exc:  # Ray's task error subclasses the task's own exception type
                raise SimulationInputError(str(exc.args[0]) if exc.args else str(exc)) from None
            yield position, result
