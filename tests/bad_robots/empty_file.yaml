# bad robot: an empty file
