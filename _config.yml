title: "Learning and Validation of Human Control Strategies — an executable reproduction"
author: hcs-book
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns: [_build, .venv, "**.ipynb_checkpoints", README.md, tests, benchmarks, scripts]

execute:
  execute_notebooks: force
  timeout: 3600
  allow_errors: false

parse:
  myst_enable_extensions:
    - amsmath
    - dollarmath
    - colon_fence
    - deflist

bibtex_bibfiles:
  - book/references.bib

sphinx:
  extra_extensions:
    - sphinx-mathjax-offline   # MathJax 3 shipped with the build: formulas render offline
    - sphinx_exercise          # labelled exercises; gated solutions whose code cells the build executes
  local_extensions:
    chapter_numbers: _ext   # exercises numbered per chapter (8.1, 8.2, ...; A.1 in an appendix)
    wide_figures: _ext      # a figure wider than the text uses the margin, and the contents sidebar steps aside
  config:
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    bibtex_reference_style: author_year
    suppress_warnings: ["mystnb.unknown_mime_type"]
    html_show_copyright: false

html:
  use_repository_button: false
  home_page_in_navbar: true
