"""The study code of the pipeline, as plain functions (no ``snakemake`` object).

Specs (what a study is, built once from its validated config; no plotting):

* :mod:`.spec` - StudySpec and RunSpec, a study's points and run files;
* :mod:`.validate` - the one validator of every study config (names, numbers, schemas);
* :mod:`.catalog` - study names -> specs: the main study, the side studies' configs;
* :mod:`.accuracy_spec`, :mod:`.stability_spec`, :mod:`.sensitivity_spec`,
  :mod:`.reproduction_spec` - the side studies' runs.

The studies (each function takes its study's spec where it needs one):

* :mod:`.common` - logging, running one study point;
* :mod:`.runs` - every study's runs -> datasets (the one reader of run files), trajectories;
* :mod:`.paper` - Fig. 3's state, Table 1;
* :mod:`.accuracy`, :mod:`.accuracy_table`, :mod:`.accuracy_figures` - run time against error;
* :mod:`.stability`, :mod:`.spectral` - the largest stable dt, the spectral radius of C_p T;
* :mod:`.sensitivity` - the knobs' table, power laws and figures;
* :mod:`.reproduction` - the force convention's verdict.

Figures: :mod:`.plotkit` (layout, styles, caption sentences, writing a figure),
:mod:`.figures` (the registry of the paper's figures), :mod:`.paper_figures`
(Figs. 3-9, the profile), :mod:`.topology_figures` (the topology, the chain sizes).

Each rule of workflow/rules/ has one short entry script in workflow/scripts/
that unpacks ``snakemake`` and calls one function here. Everything from
simcore comes through its public API (``simcore``, ``simcore.measure.analysis``,
``simcore.bench``, ``simcore.model.timescales``; the rules' ``simcore.runs.resources``),
as tests/workflow/test_public_api.py checks.
"""
