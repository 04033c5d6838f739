# Fuzz targets: libFuzzer when -Dfuzzing=true (clang), else a corpus-replay driver run as tests.
