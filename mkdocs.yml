# The trajbench documentation site: `mkdocs build --strict` (offline; CI builds it in .ci/run).
site_name: trajbench
site_description: >-
  Multi-objective optimisers benchmarked on obstacle-avoiding trajectory planning for a
  7-DOF arm, and on ZDT/DTLZ
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false

theme:
  name: readthedocs      # MkDocs' own theme: no extra dependency, nothing fetched
  highlightjs: false     # (its highlight.js would come from a CDN)
  navigation_depth: 3
  prev_next_buttons_location: both

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_submodules: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            heading_level: 3
            filters: ["!^_"]
            show_if_no_docstring: false

markdown_extensions:
  - admonition
  - attr_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.details

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Getting started:
      - Installation: install.md
      - Experiments: experiments.md
  - Guides:
      - Your optimiser against the field: guide-own-optimiser.md
      - "Your arm in your cell: which optimiser?": guide-own-arm.md
      - A big study on a cluster: guide-cluster.md
  - The problem:
      - Specification: spec.md
      - The robot problems: robot-problem.md
      - The Panda problems: panda.md
      - The trajectory suite: suite.md
      - Deviations: deviations.md
  - Results:
      - Optimisers: optimisers.md
      - Optimisers from outside pymoo: outside.md
      - The gradient baseline: gradient.md
      - "Comparison: every optimiser": comparison.md
      - Indicators and statistics: indicators.md
      - Reference sets: references.md
      - Runtimes, ECDFs and ERT: runtimes.md
      - The paper's study: reproduction.md
      - Reference values: reference-values.md
  - Extending:
      - Overview: extending/index.md
      - Algorithms: extending/algorithms.md
      - Problems: extending/problems.md
      - Indicators: extending/indicators.md
      - Figures: extending/figures.md
      - Commands: extending/commands.md
  - Reference:
      - The run store: store.md
      - Layout of the code: architecture.md
      - Tests: testing.md
      - API reference: api.md
  - Development notes:
      - Measurements (performance history): measurements.md
      - Changelog: changelog.md
