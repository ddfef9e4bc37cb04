site_name: colmap-holdout
site_description: Track-leakage-free hold-out self-validation and external accuracy checks for COLMAP reconstructions
docs_dir: docs
# The included outputs are not pages of their own.
exclude_docs: |
  outputs/
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
extra_css:
  - stylesheets/extra.css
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
  - attr_list
  - pymdownx.highlight
  - pymdownx.superfences
  # Command outputs are written by scripts/docs_outputs.py into docs/outputs/ and included
  # inside the pages' code fences: --8<-- "outputs/NAME.txt". A missing file fails the build.
  - pymdownx.snippets:
      base_path: [docs]
      check_paths: true
nav:
  - Home: index.md
  - Walkthroughs:
      - Check your own delivery: delivery.md
      - Check a COLMAP delivery: walkthroughs/colmap-delivery.md
      - Check an OpenDroneMap project: walkthroughs/opendronemap.md
      - Reproduce the paper: walkthroughs/paper.md
  - Reference by command:
      - score: score.md
      - align: align.md
      - check: check.md
      - elevation: elevation.md
      - points: points.md
      - survey data: survey_data.md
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
  - Layout, data and licences: layout.md
