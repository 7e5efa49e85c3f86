"""The study code of the pipeline, as plain functions (no ``snakemake`` object).

* :mod:`.common` - logging, figure files, running one study point;
* :mod:`.paper` - the paper's study: run files -> datasets, Fig. 3's state, Table 1;
* :mod:`.paper_figures` - Figs. 3-9 from the datasets;
* :mod:`.chains` - contact pairs and chains of one frame (networkx), for Fig. 3;
* :mod:`.accuracy`, :mod:`.accuracy_table`, :mod:`.accuracy_figures` - run time against error;
* :mod:`.stability`, :mod:`.spectral` - the largest stable dt, the spectral radius of C_p T.

Each rule of workflow/rules/ has one short entry script in workflow/scripts/
that unpacks ``snakemake`` and calls one function here. Everything from
simcore comes through its public API (``simcore``, ``simcore.analysis``,
``simcore.bench``).
"""
