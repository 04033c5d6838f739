# daemon/: gaitd, the only place with DDS entities, threads, the gallery
# store, configuration and logs. (Filled in by the daemon work.)
