site_name: colmap-holdout
docs_dir: docs
theme:
  name: material
strict: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - toc:
      slugify: !!python/object/apply:pymdownx.slugs.slugify {kwds: {case: lower}}
  - tables
  - admonition
nav:
  - Home: index.md
  - Reference by command:
      - score: score.md
      - align: align.md
      - check: check.md
      - points: points.md
      - report: report.md
      - remap: remap.md
      - subsample: subsample.md
      - corrupt: corrupt.md
      - sweep: sweep.md
      - stats: stats.md
      - plot: plot.md
      - graph: graph.md
      - opensfm: opensfm.md
      - surfaces: surfaces.md
  - Results: results.md
  - Reliability: reliability.md
