# An existing dask.distributed cluster: executor.address=tcp://HOST:PORT
kind: dask
address: ""
connect_timeout: 10.0
