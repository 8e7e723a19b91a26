# The documentation site: `make docs` builds it into build/site (mkdocs build --strict).
# Pages are Markdown in docs/; tests/test_docs.py runs their code blocks as written.
site_name: elastic-motion
site_description: Motion planning for robots with elastic joints
docs_dir: docs
site_dir: build/site
strict: true
exclude_docs: |
  drafts/
  *.py
theme:
  name: material
  font: false                  # the system's fonts: the site needs no network to be read
  features: [navigation.sections, navigation.top, navigation.footer, content.code.copy, search.suggest,
             toc.follow]
  palette: {primary: indigo}
markdown_extensions:
  - admonition
  - tables
  - attr_list
  - toc: {permalink: true}
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.highlight: {use_pygments: true}
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            extensions: [docs/griffe_roles.py]
            show_source: false
            members_order: source
            group_by_category: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: false
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            filters: ["!^_"]
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - Trajectories: guide/trajectories.md
      - Limit checks: guide/checks.md
      - Logs: guide/logs.md
      - Planning: guide/planning.md
      - The limit-check command: guide/cli.md
      - Batch checks and drive sizing: guide/batch.md
      - Simulation: guide/simulation.md
  - Robot files: robot-files.md
  - Theory:
      - The elastic inverse dynamics: theory/algorithm.md
      - The order rule: theory/order-rule.md
      - Verification: theory/verification.md
  - Safety and input limits: safety.md
  - Benchmarks: benchmarks.md
  - Architecture: architecture.md
  - API reference:
      - planner: api/planner.md
      - planner.trajectories: api/trajectories.md
      - planner.samples: api/samples.md
      - planner.limits: api/limits.md
      - planner.planning: api/planning.md
      - planner.simulation: api/simulation.md
      - planner.io: api/io.md
      - planner.io.outputs: api/outputs.md
      - planner.batch: api/batch.md
      - planner.plotting, motion_page: api/plots.md
      - dynamics: api/dynamics.md
      - dynamics.drives: api/drives.md
      - dynamics.drake_systems: api/drake_systems.md
      - dynamics.rotor_plant, verification: api/verification.md
      - models: api/models.md
  - Changelog: changelog.md
