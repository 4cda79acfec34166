# breakup::statistics: the campaign statistics (pure kernels), the data of `breakup report` (reading
# campaign.h5, writing /stats and the report's CSV) and the measured-data comparison. No MPI, no process
# spawning: the command line (breakup::campaign) runs scripts/report.py.
breakup_module(statistics DEPS breakup::io Boost::headers Threads::Threads)
