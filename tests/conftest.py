"""Suite-wide setup: the tests run on one BLAS thread, as the ``ecoacc`` command and its workers
do (:mod:`ecoacc.blas_threads`), so that they check the numbers a user's command gives (to the
last bit) and two test workers do not spin on each other's cores."""

from ecoacc.blas_threads import limit_blas_threads

limit_blas_threads()
