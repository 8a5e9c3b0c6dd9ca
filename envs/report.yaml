# Tables and plots (rules quality_report, hard_objects, report) for --sdm conda; pinned like pyproject.toml.
name: pose6daug-report
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.12
  - pip
  - pip:
      - numpy>=2.0,<2.3
      - isal>=1.7
      - pandas>=2.2,<3
      - scipy>=1.13  # the report's exact McNemar test
      - pyarrow>=17
      - matplotlib>=3.8
