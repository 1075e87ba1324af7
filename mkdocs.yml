site_name: aemcarl
site_description: Crowd-aware robot navigation - a CrowdNav-exact Gymnasium simulator, AEMCARL and its baselines
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Getting started: guide/getting-started.md
  - The CrowdNav protocol: protocol.md
  - Guides:
      - Train your first policy: guide/train.md
      - Train for real crowds: guide/crowds.md
      - Add a human model: guide/human-models.md
      - Policies and adding one: guide/policies.md
      - Walls, doors and pillars: guide/obstacles.md
      - On a robot: guide/robot.md
  - Metrics: metrics.md
  - Reliability: reliability.md
  - Benchmark: benchmark.md
  - Shipped checkpoints: checkpoints.md
  - Results: results.md
  - The ceiling: ceiling.md
  - The paper's claims: reproduction.md
  - API reference: reference.md
markdown_extensions:
  - tables
  - admonition
  - pymdownx.highlight
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            heading_level: 3
            members_order: source
            filters: ["!^_"]
