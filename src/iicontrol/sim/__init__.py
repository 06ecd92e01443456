"""Generic simulation tools: tableaus, the closed-loop engine, delay history, results."""
