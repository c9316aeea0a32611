<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="newton"
  guid="{3d5f7a9c-1e2b-4d6f-8a0c-2e4a6c8e0b13}"
  description="One Newton step for the square root of r: y = (u + r/u)/2 (a test FMU)"
  generationTool="phri-cosim tests/models/c"
  variableNamingConvention="structured">

  <CoSimulation
    modelIdentifier="newton"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="1"/>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Events (the model has none)"/>
    <Category name="logStatusError" description="Calls that fail (always logged)"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>

  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="r" valueReference="0" description="The number whose square root y approaches"
                    causality="parameter" variability="fixed" initial="exact">
      <Real start="2" unit="1"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="u" valueReference="1" description="The guess (0 is a pole of y)"
                    causality="input" variability="continuous">
      <Real start="1" unit="1"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="y" valueReference="2" description="The next guess, (u + r/u)/2"
                    causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="2" dependenciesKind="dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="2"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
