// Placeholder: the closed-loop behaviour session lands with issue 5.
#pragma once
