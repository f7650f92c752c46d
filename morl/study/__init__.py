"""Studies: a YAML file describes a grid of runs; ``morl study FILE`` runs it and analyses it.

The pipeline is validate (:mod:`morl.study.validate`) -> expand (:mod:`morl.study.expand`) ->
run on a backend (:mod:`morl.study.backends`), with the driver (:mod:`morl.study.runner`) writing
``results/<study>/`` (:mod:`morl.study.layout`) -> its analysis (:mod:`morl.study.analysis`)
and its figures and report (:mod:`morl.study.report`).
"""
