"""Fault campaigns: thousands of sampled in-flight rotor failures, flown on a
process pool or a Dask cluster, stored as Parquet, summarised and drawn.

One concern per module:

- :mod:`.spec`: the YAML spec (dataclasses) and its checks;
- :mod:`.load`: a spec file read, checked and resolved (configuration, worlds);
- :mod:`.sampler`: the parameters of case ``i`` from (seed, ``i``) alone;
- :mod:`.trim`: the trimmed cruise state a single flight starts in;
- :mod:`.cases`: a case's picklable task and its flight in a worker;
- :mod:`.outcome`: recovered, crashed, not_settled, error;
- :mod:`.executors`: serial, process pool and Dask backends (Executors);
- :mod:`.runner`: running the unfinished cases, writing rows as they finish;
- :mod:`.results`: the Parquet parts and ``campaign.json`` (resume);
- :mod:`.stats`: the Wilson interval and the printed rates of every table;
- :mod:`.summary`: rates with Wilson intervals, the table;
- :mod:`.report`: the figures.

The command line is ``rotorloss campaign`` (:mod:`rotorloss_drake.cli.campaign`);
``docs/campaigns.md`` is the user's guide.
"""
