format: jb-book
root: book/intro
parts:
  - caption: Front matter
    chapters:
      - file: book/deviations
      - file: book/references
  - caption: The thesis, chapter by chapter
    chapters:
      - file: chapters/ch01_introduction
      - file: chapters/ch02_experimental_design
      - file: chapters/ch03_cascade_ndekf
      - file: chapters/ch04_continuous_hcs
      - file: chapters/ch05_discontinuous_hcs
      - file: chapters/ch06_model_validation
      - file: chapters/ch07_human_to_human
      - file: chapters/ch08_human_to_model
      - file: chapters/ch09_conclusion
  - caption: Appendices
    chapters:
      - file: chapters/appA_human_control_data
      - file: chapters/appB_hmm_training
      - file: chapters/appC_your_driving
