# filled in by the operator-application work (issue 4)
