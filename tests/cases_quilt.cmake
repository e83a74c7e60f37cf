texres_test(quilt seams histogram deterministic generator small_sizes)
