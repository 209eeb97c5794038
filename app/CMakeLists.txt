# silo executable (filled in by the engine issue)
