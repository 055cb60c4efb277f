"""Audits of the STAR-Bench pipeline against simulator truth (sim datasets only; truth read from files).

Public entry points: `star_vlm.audit.run.run_audit` (the `star-vlm audit` command) and
`star_vlm.audit.truth.truth_for_qa_records` (exact truth per QA record, for the scorer and the oracle baseline).
"""
