# The docs site: `make docs` builds it into build/docs (open build/docs/index.html; it needs
# no server and no network). Debian 12: mkdocs, mkdocs-material, mkdocstrings,
# mkdocstrings-python-handlers (tools/install-deps.sh installs them).
site_name: sarad
site_description: Safety-aware, LLM-assisted reinforcement learning for highway driving, in C++
site_dir: build/docs
docs_dir: docs
use_directory_urls: false   # plain .html links, so the site works from file://
strict: true

theme:
  name: material
  font: false               # the system's fonts: no request to Google Fonts
  features:
    - navigation.sections
    - navigation.top
    - content.code.annotate
  palette:
    primary: indigo

hooks:
  - tools/docs/mkdocs_hooks.py

extra_css:
  - assets/extra.css

plugins:
  # No search: the search plugin's worker cannot load from file://.
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            show_source: false
            show_root_heading: true
            show_if_no_docstring: false
            show_signature_annotations: true
            merge_init_into_class: true
            filters: ["!^_"]
            members_order: source
            docstring_style: sphinx
            heading_level: 2

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - The simulator: simulator.md
      - Python package: python.md
      - Training: training.md
      - The LLM expert: llm.md
      - Collision predictor and shield: safety.md
      - Retrieval memory: memory.md
      - Experiments, local and on Slurm: experiments.md
      - Rendering episodes: render.md
  - Results:
      - The paper's reproduction: reproduction.md
      - Beyond the paper: beyond.md
      - "Report: the paper's five variants": results/paper-160k/report.md
      - "Report: penalty transitions": results/penalty-160k/report.md
      - "Report: the SARAD+ ablation": results/sarad-plus-160k/report.md
      - "Report: the first ablation": results/sarad-plus-160k/first-ablation/report.md
      - "Report: PPO, 2M steps": results/ppo-2m/report.md
      - "Report: PPO and sarad-plus, 500k steps": results/ppo-vs-plus-500k/report.md
      - "Report: DAgger, 200k steps": results/dagger-200k/report.md
      - "Report: sarad-drive, 200k steps": results/sarad-drive/report.md
  - Reference:
      - CLI: reference/cli.md
      - Python API: reference/python-api.md
  - Design and architecture: design.md
  - Known limits: limits.md
