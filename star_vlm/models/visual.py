"""Visual inputs of a QA record for the model, with the processor's patches computed once per image.

Three training-config options (`data.*`), all off for real checkpoints (their processors see the records exactly as
`star-vlm bench` wrote them):

- `cache_images`: the processor's patches of every frame that more than one record uses are computed once and
  kept; the batch is then assembled from them. With the other two options off the batch is identical to the
  processor's own (tested), so the cache only saves time.
- `marker_crop_px`: besides the whole frames, a square of this side (working-resolution pixels) centred on the
  queried pixel is cut from each of the K frames at full working resolution: the arrow (drawn on the keyframe crop,
  as the bench draws it) and the object under it are seen at a resolution the whole frame cannot afford. The whole
  keyframe is then the unmarked keyframe (`clean_image`), shared by all queries of the keyframe; the marker is in
  the crop and the pixel coordinates are in the question. The arrow is drawn as `star_vlm.qa.frames` draws it
  (`record.marker`), or cut from the marked keyframe file of records that carry no marker. With `crop_marker`
  off both crops are unmarked (cut from `clean_image`): the queried pixel is the crop's centre (shifted only where
  the crop meets the image edge), and the arrow, which covers much of a small crop and is drawn on the keyframe
  only, no longer hides the object or fills the frame difference of a stacked patch.
- `stack_frames`: K = 2 frames (or crops) go in as the two temporal slices of one Qwen-VL patch (as Qwen-VL encodes
  two video frames), so the patch embedding sees the frame difference directly; half the visual tokens.

Shapes: patches (n_patches, C * T * p * p) float32, grid (t, h, w) in patches; T = temporal_patch_size.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import torch
from PIL import Image

from star_vlm.errors import StarVLMError
from star_vlm.evaluate.records import IMAGE_PLACEHOLDER, QARecord
from star_vlm.qa.frames import frame_rgb, open_image
from star_vlm.qa.marker import draw_arrow


@dataclass(frozen=True)
class VisualOptions:
    """The input options of `DataSettings` that change what the model sees."""

    max_frames: int
    max_pixels: int
    marker_crop_px: int = 0
    stack_frames: bool = False
    cache_images: bool = False
    crop_marker: bool = True  # the arrow drawn on the keyframe crop (False: unmarked crops centred on the pixel)

    @classmethod
    def of(cls, data) -> "VisualOptions":
        """From a DataSettings or its JSON dump (star_vlm_meta.json); missing keys take the defaults."""
        get = data.get if isinstance(data, dict) else lambda k, d=None: getattr(data, k, d)
        return cls(int(get("max_frames", 2)), int(get("max_pixels", 128 * 128)), int(get("marker_crop_px", 0) or 0),
                   bool(get("stack_frames", False)), bool(get("cache_images", False)),
                   bool(get("crop_marker", True)))

    @property
    def plain(self) -> bool:
        """True when the model sees the records' own images only (the processor path)."""
        return not self.marker_crop_px and not self.stack_frames


def n_visual_items(record: QARecord, options: VisualOptions) -> int:
    """Images the model gets for `record`: K frames (1 when stacked), twice that with marker crops (records with a
    queried pixel; the ego question has none)."""
    k = min(options.max_frames, len(record.images))
    per_view = 1 if options.stack_frames else k
    return per_view * (2 if options.marker_crop_px and record.pixel is not None else 1)


def crop_origin(pixel: tuple[int, int], width: int, height: int, side: int) -> tuple[int, int]:
    """Top-left corner (x0, y0) of the side x side window centred on pixel, shifted to stay inside the image."""
    return (int(np.clip(pixel[0] - side // 2, 0, max(0, width - side))),
            int(np.clip(pixel[1] - side // 2, 0, max(0, height - side))))


def _crop(image_rgb: np.ndarray, pixel: tuple[int, int], side: int) -> np.ndarray:
    """(side, side, 3) window centred on pixel (x, y), shifted to stay inside the image (edge-padded if smaller)."""
    h, w = image_rgb.shape[:2]
    if h < side or w < side:
        image_rgb = np.pad(image_rgb, ((0, max(0, side - h)), (0, max(0, side - w)), (0, 0)), mode="edge")
        h, w = image_rgb.shape[:2]
    x0, y0 = crop_origin(pixel, w, h, side)
    return image_rgb[y0:y0 + side, x0:x0 + side].copy()  # a copy: a view would keep the whole frame alive


class VisualEncoder:
    """Patches of the records' visual items, assembled into model batches (see the module docstring)."""

    def __init__(self, processor, options: VisualOptions):
        self.processor = processor
        self.options = options
        ip = processor.image_processor
        self.temporal = int(ip.temporal_patch_size)
        self.merge = int(ip.merge_size)
        self.patch = int(ip.patch_size)
        if options.stack_frames and (options.max_frames != 2 or self.temporal != 2):
            raise StarVLMError(f"data.stack_frames needs data.max_frames 2 and a temporal patch of 2 frames "
                               f"(got {options.max_frames} and {self.temporal})")
        unit = self.patch * self.merge
        if options.marker_crop_px % unit:
            raise StarVLMError(f"data.marker_crop_px is {options.marker_crop_px}; it must be a multiple of "
                               f"{unit} (patch {self.patch} x merge {self.merge})")
        self._frames: dict[str, tuple[np.ndarray, tuple[int, int, int]]] = {}  # path -> processor patches, grid
        self._crops: dict[str, list[np.ndarray]] = {}  # record id -> K crops (uint8 RGB)
        self._shared: set[str] = set()

    # --- per-image patches -------------------------------------------------------------------------------------
    def _process(self, images: list[Image.Image], crop: bool = False) -> list[tuple[np.ndarray, tuple]]:
        kwargs = {}
        if crop:
            side = self.options.marker_crop_px
            kwargs["size"] = {"shortest_edge": side * side, "longest_edge": side * side}
        out = self.processor.image_processor(images=images, return_tensors="np", **kwargs)
        grids = [tuple(int(v) for v in g) for g in out["image_grid_thw"]]
        sizes = np.cumsum([0] + [int(np.prod(g)) for g in grids])
        return [(out["pixel_values"][a:b], g) for a, b, g in zip(sizes[:-1], sizes[1:], grids)]

    def _load(self, path: str, record: QARecord) -> Image.Image:
        """RGB frame; JPEG decoding reduced (PIL draft) to about the pixel budget before the processor resizes."""
        try:
            img = open_image(record, path)  # the marked keyframe drawn on read where not materialized
            if img.format == "JPEG":
                scale = (img.width * img.height / self.options.max_pixels) ** 0.5
                img.draft("RGB", (max(1, int(img.width / scale)), max(1, int(img.height / scale))))
            return img.convert("RGB")
        except OSError as exc:
            raise StarVLMError(f"record {record.id!r}: cannot read image {path}: {exc}") from None

    def frame_paths(self, record: QARecord) -> tuple[str, ...]:
        """The whole frames of `record`, oldest first; with marker crops the keyframe is the unmarked one."""
        paths = record.images[-self.options.max_frames:]
        if self.options.marker_crop_px:
            if not record.clean_image:
                raise StarVLMError(f"record {record.id!r}: data.marker_crop_px needs 'clean_image' in the record")
            paths = (*paths[:-1], record.clean_image)
        return paths

    def _frame_patches(self, paths: Sequence[str], record: QARecord) -> list[tuple[np.ndarray, tuple]]:
        missing = [p for p in paths if p not in self._frames]
        fresh = dict(zip(missing, self._process([self._load(p, record) for p in missing]))) if missing else {}
        for p, value in fresh.items():
            if self.options.cache_images and p in self._shared:
                self._frames[p] = (value[0].copy(), value[1])  # a copy: a view keeps the whole call alive
        return [self._frames.get(p) or fresh[p] for p in paths]

    def _record_crops(self, record: QARecord) -> list[np.ndarray]:
        if record.id in self._crops:
            return self._crops[record.id]
        crops = self._cut(record, {p: frame_rgb(record, p) for p in self._crop_sources(record)})
        if self.options.cache_images:
            self._crops[record.id] = crops
        return crops

    def _crop_sources(self, record: QARecord) -> tuple[str, ...]:
        """Files the crops are cut from: the earlier frames, then the unmarked keyframe where the record says how
        its arrow is drawn (`marker`), else its marked keyframe file as it is."""
        earlier = record.images[-self.options.max_frames:-1]
        unmarked = record.marker is not None or not self.options.crop_marker
        return (*earlier, record.clean_image if unmarked else record.images[-1])

    def _cut(self, record: QARecord, decoded: dict[str, np.ndarray]) -> list[np.ndarray]:
        """K crops around the queried pixel: the earlier frames as they are, the keyframe with its arrow (unmarked
        with `crop_marker` off)."""
        side = self.options.marker_crop_px
        sources = self._crop_sources(record)
        crops = [_crop(decoded[p], record.pixel, side) for p in sources[:-1]]
        key = decoded[sources[-1]]
        if record.marker is None or not self.options.crop_marker:  # a marked file (arrow in it), or no arrow wanted
            crops.append(_crop(key, record.pixel, side))
            return crops
        h, w = key.shape[:2]
        if h < side or w < side:  # smaller than the crop: draw on the whole (small) frame
            crops.append(_crop(draw_arrow(key, record.pixel, record.marker), record.pixel, side))
            return crops
        # Drawn on a window of twice the crop side around the pixel, not the whole image (cost per record): the
        # window reaches the image edge or extends past the arrow's length, so the arrow direction is the one the
        # bench chooses on the whole image; the crop lies inside the window.
        x, y = record.pixel
        wx0, wy0 = max(0, x - side), max(0, y - side)
        marked = draw_arrow(key[wy0:min(h, y + side), wx0:min(w, x + side)], (x - wx0, y - wy0), record.marker)
        cx0, cy0 = crop_origin(record.pixel, w, h, side)
        crops.append(marked[cy0 - wy0:cy0 - wy0 + side, cx0 - wx0:cx0 - wx0 + side].copy())
        return crops

    # --- preparation -------------------------------------------------------------------------------------------
    def prepare(self, records: Sequence[QARecord]) -> None:
        """Note which frames several records share; with `cache_images`, compute their patches and the marker crops
        now, one decode per keyframe."""
        uses = Counter(p for r in records for p in self.frame_paths(r))
        self._shared = {p for p, n in uses.items() if n > 1}
        if not self.options.cache_images:
            return
        by_key: dict[str, list[QARecord]] = {}
        for r in records:
            by_key.setdefault(r.clean_image or r.images[-1], []).append(r)
        for group in by_key.values():
            for r in group:
                self._frame_patches(self.frame_paths(r), r)
            if self.options.marker_crop_px:
                todo = [r for r in group if r.id not in self._crops and r.pixel is not None]
                if todo:
                    decoded: dict[str, np.ndarray] = {}
                    for r in todo:
                        for p in self._crop_sources(r):
                            if p not in decoded:
                                decoded[p] = frame_rgb(r, p)
                        self._crops[r.id] = self._cut(r, decoded)

    # --- assembly ----------------------------------------------------------------------------------------------
    def _stack(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """One patch set whose temporal slices are frame a's then frame b's (each processor patch repeats its
        frame over the T slices)."""
        c, p = 3, self.patch
        ta = a.reshape(len(a), c, self.temporal, p, p)
        tb = b.reshape(len(b), c, self.temporal, p, p)
        return np.concatenate([ta[:, :, :1], tb[:, :, :1]], axis=2).reshape(len(a), -1)

    def visual_items(self, record: QARecord) -> list[tuple[np.ndarray, tuple]]:
        """(patches, grid) of each visual item of `record`, in prompt order: whole frames, then crops."""
        views = [self._frame_patches(self.frame_paths(record), record)]
        if self.options.marker_crop_px and record.pixel is not None:
            crops = self._record_crops(record)
            views.append(self._process([Image.fromarray(c) for c in crops], crop=True))
        items = []
        for view in views:
            if self.options.stack_frames:
                if len(view) != 2:
                    raise StarVLMError(f"record {record.id!r}: data.stack_frames needs 2 frames, got {len(view)}")
                items.append((self._stack(view[0][0], view[1][0]), view[1][1]))
            else:
                items += view
        return items

    def messages(self, record: QARecord, with_answer: bool) -> list[dict]:
        parts = record.question.split(IMAGE_PLACEHOLDER)
        text = parts[0] + "".join(parts[1:])
        content = [{"type": "image"} for _ in range(n_visual_items(record, self.options))]
        messages = [{"role": "user", "content": content + [{"type": "text", "text": text}]}]
        if with_answer:
            messages.append({"role": "assistant", "content": [{"type": "text", "text": record.answer}]})
        return messages

    def encode(self, records: Sequence[QARecord], with_answer: bool, padding_side: str) -> dict:
        """Model inputs as the processor builds them: image pads expanded per item grid, padded token ids,
        attention mask, modality type ids, pixel_values (sum of patches, C*T*p*p), image_grid_thw."""
        proc = self.processor
        texts, patches, grids = [], [], []
        pad = proc.image_token
        for r in records:
            text = proc.apply_chat_template(self.messages(r, with_answer), tokenize=False,
                                            add_generation_prompt=not with_answer)
            items = self.visual_items(r)
            pieces = text.split(pad)
            if len(pieces) != len(items) + 1:
                raise StarVLMError(f"record {r.id!r}: {len(pieces) - 1} image placeholders for {len(items)} items")
            expanded = pieces[0]
            for (rows, grid), rest in zip(items, pieces[1:]):
                expanded += pad * (int(np.prod(grid)) // self.merge ** 2) + rest
                patches.append(rows)
                grids.append(grid)
            texts.append(expanded)
        proc.tokenizer.padding_side = padding_side
        batch = proc.tokenizer(texts, padding=True, return_tensors="pt")
        batch["mm_token_type_ids"] = torch.tensor(proc.create_mm_token_type_ids(batch["input_ids"]))
        batch["pixel_values"] = torch.from_numpy(np.ascontiguousarray(np.concatenate(patches), dtype=np.float32))
        batch["image_grid_thw"] = torch.tensor(grids, dtype=torch.long)
        return batch
