"""Jobs: end-to-end runs that write a report folder (the paper reproduction, case studies)."""
