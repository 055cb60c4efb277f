"""Occlusion filters of the STAR-Bench pipeline.

Radar points: every filter is registered by name (`registry.FILTERS`, selected by the bench config's `filter.name`)
and runs batched over keyframes on one `FilterInputs`; see docs/FILTERS.md. Annotation boxes: the paper's IoU
filter (`iou`). The paper's radar rule is also callable directly (`neighbours`).
"""
from star_vlm.filters.inputs import FilterInputs
from star_vlm.filters.iou import box_iou, iou_keep_mask, iou_keep_mask_batch
from star_vlm.filters.neighbours import occlusion_keep_mask, occlusion_keep_mask_batch
from star_vlm.filters.registry import FILTERS, Filter, apply_filter, get_filter

__all__ = ["FILTERS", "Filter", "FilterInputs", "apply_filter", "box_iou", "get_filter", "iou_keep_mask",
           "iou_keep_mask_batch", "occlusion_keep_mask", "occlusion_keep_mask_batch"]
