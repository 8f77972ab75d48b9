"""Uncertainty and sensitivity of the crawl over the inputs' sourced bands (``inchworm-mj uncertainty``):
``inputs`` which inputs a run samples, ``analysis`` the SALib design and indices, ``study`` the run and its log,
``commands`` the command."""
