# scenario tests of privauction-sim: added below
