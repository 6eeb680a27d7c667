build/bench/alcal-bench --benchmark_filter='BM_MaxDet|BM_Bait|BM_Lcmd' --benchmark_min_time=0.3
