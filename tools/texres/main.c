#include "texres/texres.h"
#include <stdio.h>
int main(void) { puts("texres"); return 0; }
