# The documentation site: tools/docs.sh builds it (mkdocs build --strict) into build/docs-site.
site_name: regiontrack
site_description: Multi-robot region tracking control, simulated (Bullet, FCL, OSMesa, MPI, Python)
docs_dir: docs
site_dir: build/docs-site
strict: true
use_directory_urls: false

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - toc.follow

markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - attr_list

nav:
  - Home: README.md
  - Getting started: getting-started.md
  - Tutorials:
      - Reproduce the paper's figures: tutorials/paper-figures.md
      - Your own controller in Python: tutorials/own-controller.md
      - An actuator-limit study: tutorials/actuator-limits.md
      - Obstacles: tutorials/obstacles.md
      - A study on a cluster: tutorials/cluster.md
  - Reference:
      - Scene keys: reference/scenes.md
      - Study files: reference/studies.md
      - Command line: reference/cli.md
      - Output files and columns: reference/outputs.md
      - Python API: reference/python.md
      - C++ API (installed package): reference/cpp.md
  - Explanations:
      - The controller, derived: controller.md
      - Obstacles, derived: obstacles.md
      - Actuator limits: saturation.md
      - Smooth potentials: smooth_potentials.md
      - How the code is organised: explanations/architecture.md
  - Performance: performance.md
  - Reliability: reliability.md
  - Development and tests: development.md
