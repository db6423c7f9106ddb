"""What ``pkm-ked check`` reports: a readable summary of a robot (describe) and the mobility and rank analysis at the reference pose (check)."""
