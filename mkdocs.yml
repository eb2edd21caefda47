site_name: sphere_opt
site_description: Dynamics and trajectory optimisation of a pendulum-driven spherical rolling robot, on CasADi
docs_dir: docs
exclude_docs: |
  hooks/
theme:
  name: material
  features: [navigation.sections, navigation.top, content.code.copy]
markdown_extensions:
  - admonition
  - tables
  - toc: {permalink: true}
  - pymdownx.superfences
hooks:
  - docs/hooks/generate.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            show_root_heading: true
            show_source: false
            members_order: source
            docstring_options: {warn_missing_types: false, warn_unknown_params: false}
nav:
  - Home: index.md
  - Tutorials:
      - The first solve: tutorials/first-solve.md
      - Your own problem: tutorials/own-problem.md
      - Reading a result: tutorials/reading-a-result.md
      - Figures, animation, MuJoCo: tutorials/figures.md
  - How-to guides:
      - Choose a solver: how-to/choose-a-solver.md
      - Warm starts and --guess: how-to/warm-starts.md
      - Run on a Dask cluster: how-to/dask.md
      - Add a model, a solver, an objective term: how-to/extend.md
      - Track a plan in closed loop: how-to/track.md
  - Reference:
      - Command line: reference/cli.md
      - Problem file: reference/problem-file.md
      - Problem catalogue: reference/catalogue.md
      - Models: reference/models.md
      - Result folder: reference/result-folder.md
      - Python API: reference/api.md
  - Explanation:
      - Models and conventions: explanation/models.md
      - Methods: explanation/methods.md
      - Architecture: explanation/architecture.md
  - Results: results.md
  - Benchmarks: benchmarks.md
  - Log: log.md
