"""Training data for the surrogates: parameter spaces, designs of experiments, the crash-safe
dataset store and the local / Dask runners (`tpjb train`)."""
