"""The manual audit's text side: statements extracted from manuals (`extract`), which
`lint --audit` (`compiler/lint/audit.py`) matches against a spec's citations. Kept out of
`lint/`, whose modules locate names by spans and never search text."""
